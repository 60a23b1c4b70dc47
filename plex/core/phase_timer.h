// Wall time per named phase of a step (data, encoder, planner, backward, optimiser, ...),
// summed while enabled: the per-stage breakdown of bench/bench_training --breakdown. Off by
// default, when a ScopedPhase costs one relaxed load. Phases may nest (the encoder inside
// the forward pass); each is timed on its own. Times are host wall time: on CUDA they are
// launch times unless the caller synchronises. No torch here.
#pragma once

#include <map>
#include <string>

namespace plex {

// Turns collection on or off (process-wide) and clears what was collected.
void EnablePhaseTimes(bool on);
bool PhaseTimesEnabled();

// Seconds and calls per phase name since the last EnablePhaseTimes; thread-safe.
struct PhaseTotal {
  double seconds = 0;
  long calls = 0;
};
std::map<std::string, PhaseTotal> PhaseTimes();

class ScopedPhase {
 public:
  explicit ScopedPhase(const char* name);  // `name` must outlive the scope (a literal)
  ~ScopedPhase();
  ScopedPhase(const ScopedPhase&) = delete;
  ScopedPhase& operator=(const ScopedPhase&) = delete;

 private:
  const char* name_;
  long long start_ns_;  // 0 when collection was off at construction
};

}  // namespace plex
