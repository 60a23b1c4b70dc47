#include "plex/core/progress.h"

#include <cmath>
#include <cstdio>

namespace plex {

std::string FormatDuration(double s, DurationStyle style) {
  char b[48];
  if (style == DurationStyle::kClock) {
    if (!std::isfinite(s) || s < 0 || s > 1e15) return "--:--";
    const long t = static_cast<long>(s + 0.5);
    if (t >= 3600)
      std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
    else
      std::snprintf(b, sizeof b, "%ld:%02ld", t / 60, t % 60);
    return b;
  }
  if (!std::isfinite(s) || s < 0 || s > 1e15) return "?";
  if (s >= 3600)
    std::snprintf(b, sizeof b, "%lldh%02dm", static_cast<long long>(s / 3600), int(std::fmod(s, 3600) / 60));
  else if (s >= 60)
    std::snprintf(b, sizeof b, "%dm%02ds", int(s / 60), int(std::fmod(s, 60)));
  else
    std::snprintf(b, sizeof b, "%.0fs", s);
  return b;
}

double SecondsLeft(double remaining, double rate) { return rate > 0 ? remaining / rate : NAN; }

}  // namespace plex
