#include "plex/core/phase_timer.h"

#include <atomic>
#include <chrono>
#include <mutex>

namespace plex {
namespace {

std::atomic<bool> g_on{false};
std::mutex g_mu;
std::map<std::string, PhaseTotal> g_totals;

long long NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

void EnablePhaseTimes(bool on) {
  std::lock_guard<std::mutex> lock(g_mu);
  g_totals.clear();
  g_on.store(on, std::memory_order_relaxed);
}

bool PhaseTimesEnabled() { return g_on.load(std::memory_order_relaxed); }

std::map<std::string, PhaseTotal> PhaseTimes() {
  std::lock_guard<std::mutex> lock(g_mu);
  return g_totals;
}

ScopedPhase::ScopedPhase(const char* name) : name_(name), start_ns_(PhaseTimesEnabled() ? NowNs() : 0) {}

ScopedPhase::~ScopedPhase() {
  if (start_ns_ == 0) return;
  const double s = static_cast<double>(NowNs() - start_ns_) * 1e-9;
  std::lock_guard<std::mutex> lock(g_mu);
  PhaseTotal& t = g_totals[name_];
  t.seconds += s;
  ++t.calls;
}

}  // namespace plex
