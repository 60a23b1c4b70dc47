#include "plex/core/phase_timer.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

namespace plex {
namespace {

TEST(PhaseTimer, CollectsOnlyWhileEnabledNestedPhasesEachTheirOwn) {
  EnablePhaseTimes(false);
  { ScopedPhase off("off"); }
  EXPECT_TRUE(PhaseTimes().empty());

  EnablePhaseTimes(true);
  for (int i = 0; i < 3; ++i) {
    ScopedPhase outer("outer");
    ScopedPhase inner("inner");
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const auto t = PhaseTimes();
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t.at("outer").calls, 3);
  EXPECT_EQ(t.at("inner").calls, 3);
  EXPECT_GE(t.at("inner").seconds, 0.006);
  EXPECT_GE(t.at("outer").seconds, t.at("inner").seconds);

  EnablePhaseTimes(true);  // re-enabling clears what was collected
  EXPECT_TRUE(PhaseTimes().empty());
  EnablePhaseTimes(false);
}

}  // namespace
}  // namespace plex
