// The Sawyer-style tabletop suite (Meta-World design, our own MJCF): a 5-joint arm whose hand
// follows a mocap target through a weld, two effort-driven fingers, a table, fixed cameras.
// 4-D actions: xyz delta (x 1/100, mocap clipped to the task's hand box) and gripper effort
// (+1 closes). Timestep 0.0025 s, frame skip 5, 500-step episodes, hand-settling reset.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "envs/core/mujoco_env.h"
#include "envs/sawyer/task.h"

namespace plex::envs::sawyer {

inline constexpr int kStateDim = 39;
inline constexpr int kProprioDim = 8;
inline constexpr int kActionDim = 4;
inline constexpr int kFrameSkip = 5;
inline constexpr int kMaxSteps = 500;
inline constexpr int kSettleSteps = 50;

// The cameras every scene has, in this order: "corner" (Meta-World-like, front-left above),
// "topview" (straight down), "behind" (over the robot's shoulder), "side" (from the right).
const std::vector<std::string>& CameraNames();

// The full MJCF for a task: base scene + the task's objects.
std::string SceneXml(const Task& task);

class SawyerEnv : public MujocoEnv {
 public:
  SawyerEnv(std::unique_ptr<Task> task, const EnvConfig& config);
  ~SawyerEnv() override;

  const Task& task() const { return *task_; }

 private:
  TaskBase& base_task() override { return *task_; }
  void ResetArm(Rng& rng) override;
  void Settle() override;
  void Act(const std::vector<double>& action) override;
  void ObserveLowDim(Observation* obs) override;
  void SetArmForHand(const Vec3& tcp);
  void SimulateFrames(const std::array<double, 3>& mocap, double grip);

  std::unique_ptr<Task> task_;
  TaskInfo info_;
  std::array<double, 18> prev_{};  // the previous observation's state[0:18]
  bool have_prev_ = false;         // false at reset: the first observation is its own previous
  int mocap_ = -1, weld_ = -1, tcp_site_ = -1;
  int arm_qpos_[5] = {0};
  int finger_act_[2] = {0};
};

}  // namespace plex::envs::sawyer
