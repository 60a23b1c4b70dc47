// Progress lines, the one implementation: how a duration (elapsed, ETA) is written and how the
// time left follows from a rate. Used by training (`[PL] iter ... steps/s ETA 3m07s`) and
// gen-data (`... elapsed 1:02 ETA 4:10`). No torch here.
#pragma once

#include <string>

namespace plex {

enum class DurationStyle {
  kUnits,  // "42s", "3m07s", "1h05m": seconds rounded; minutes and seconds or hours and minutes truncated
  kClock,  // "0:42", "3:07", "1:05:00": rounded to whole seconds, m:ss below an hour, h:mm:ss above
};

// `seconds` as `style` writes it; "?" (kUnits) or "--:--" (kClock) when unknown (NaN, infinite,
// negative, or past 1e15 s: a rate of almost nothing).
std::string FormatDuration(double seconds, DurationStyle style);

// The seconds left for `remaining` items at `rate` items per second; NaN (unknown: written as
// "?" / "--:--") when the rate is not positive.
double SecondsLeft(double remaining, double rate);

}  // namespace plex
