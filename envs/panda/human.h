// Human-like demonstrators: a task's scripted phase machine produces the ideal command of each
// step, and a teleoperator model reshapes it the way people drive a SpaceMouse (Robomimic's
// "proficient human" data): an episode-level operating speed, a slowly drifting speed factor,
// temporally correlated (Ornstein-Uhlenbeck) hand noise, pauses, hesitation before opening or
// closing the gripper, and per-episode approach choices (hover height, a lateral approach
// offset, a misjudged target that is corrected when close). Every draw comes from a generator
// seeded by Seed(episode seed), so a demo is reproducible from its seed.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "envs/core/env.h"
#include "envs/core/rng.h"
#include "envs/core/scene.h"
#include "envs/panda/task.h"

namespace plex::envs::panda {

// Episode-level traits of the simulated operator (drawn in Reset()).
struct OperatorTraits {
  double speed = 1;        // scales translation and rotation commands, [0.35, 1]
  double noise = 0;        // OU noise std on translation commands, [0.03, 0.15]
  double pause_rate = 0;   // chance per coarse step to start a pause, [0, 0.03]
  int hesitation = 0;      // steps of stillness before a gripper change, [0, 6]
  double hover = 0.08;     // approach height above a grasp / place target, metres [0.05, 0.14]
  Vec3 approach{0, 0, 0};  // lateral via-point offset on the way in, metres (|.| <= 0.06)
  Vec3 misjudge{0, 0, 0};  // initial error of the descent target, corrected when close
};

// What a task's phase machine wants this step.
struct Intent {
  std::array<double, 7> action{};  // ideal action: OSC_POSE delta (6) + gripper (+1 closes)
  bool fine = false;               // a precise phase (aligning, inserting): less noise, no pauses
};

class HumanLikeExpert : public Expert {
 public:
  void Seed(uint64_t seed) override { rng_.Seed(seed); }
  void Reset() override;
  std::vector<double> Act(const Observation& obs) final;

  const OperatorTraits& traits() const { return traits_; }

 protected:
  // The task's phase machine: the ideal command for this state. Called once per step.
  virtual Intent Plan(const StateView& s) = 0;
  // Resets the phase machine (called by Reset() after the traits are drawn).
  virtual void OnReset() {}
  Rng& rng() { return rng_; }

  // Proportional translation towards `target` (gain per metre; saturates at +-1 per axis).
  static void MoveTo(const Vec3& eef, const Vec3& target, double gain, Intent* out);
  // Yaw the gripper towards `yaw` (radians about world z; the gripper is symmetric under pi).
  static void YawTo(const Quat& eef_quat, double yaw, double gain, Intent* out);
  // Keeps the gripper pointing straight down (corrects roll and pitch).
  static void KeepDown(const Quat& eef_quat, double gain, Intent* out);
  // The gripper's current yaw about world z (its finger axis direction, modulo pi).
  static double GripperYaw(const Quat& eef_quat);

 private:
  Rng rng_;
  OperatorTraits traits_;
  std::array<double, 3> ou_{};  // correlated hand noise state
  double drift_ = 1;            // slowly varying speed factor
  int pause_left_ = 0;
  int hesitate_left_ = 0;
  bool pending_grip_ = false;
  double last_grip_ = -1;
};

}  // namespace plex::envs::panda
