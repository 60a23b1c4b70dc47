// The Panda-style tabletop suite (Robosuite design, our own MJCF): a 7-DoF arm with Panda link
// lengths, joint limits and torque limits, a parallel-jaw gripper with two position-controlled
// fingers, torque-controlled through OSC_POSE (osc.h). 7-D actions in [-1, 1]: position delta
// (x 0.05 m), axis-angle rotation delta (x 0.5 rad), gripper (+1 closes; Robosuite's rule:
// the finger targets move 0.2 of their range per substep towards the commanded side).
// Timestep 0.002 s, 25 substeps per step (20 Hz control), horizon 700.
//
// World frame as Robosuite's: table top at z 0.8 centred at the origin, robot base at
// (-0.56, 0, 0.912) facing +x. Cameras: agentview (front, looking at the robot),
// robot0_eye_in_hand (on the hand, looking along the fingers), frontview and birdview (videos).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/core/mujoco_env.h"
#include "envs/panda/osc.h"
#include "envs/panda/task.h"

namespace plex::envs::panda {

inline constexpr int kActionDim = 7;
inline constexpr int kProprioDim = 9;
inline constexpr int kArmDofs = 7;
inline constexpr int kSubsteps = 25;
inline constexpr double kTimestep = 0.002;
inline constexpr double kFingerRange = 0.04;  // each finger's travel, metres

// Robosuite's Panda rest posture.
const std::vector<double>& InitQpos();
// The cameras every scene has, in this order.
const std::vector<std::string>& CameraNames();
// The full MJCF for a task: base scene + the task's objects.
std::string SceneXml(const Task& task);

class PandaEnv : public MujocoEnv {
 public:
  PandaEnv(std::unique_ptr<Task> task, const EnvConfig& config);
  ~PandaEnv() override;

  const Task& task() const { return *task_; }
  OscPoseController& controller() { return *osc_; }
  // Runs one control period (25 substeps) towards the controller's current goal with the
  // gripper command `grip`; Step() = SetGoalFromAction + this.
  void SimulateControlPeriod(double grip);

 private:
  TaskBase& base_task() override { return *task_; }
  void ResetArm(Rng& rng) override;
  void Settle() override;
  void Act(const std::vector<double>& action) override;
  void ObserveLowDim(Observation* obs) override;

  std::unique_ptr<Task> task_;
  std::unique_ptr<OscPoseController> osc_;
  double closedness_ = -1;  // gripper command state in [-1, 1] (+1 closed)
  Quat last_quat_{1, 0, 0, 0};
  int tcp_site_ = -1;
  std::vector<int> arm_qpos_, arm_dofs_;
  int finger_act_[2] = {0, 0};
  int finger_qpos_[2] = {0, 0};
};

}  // namespace plex::envs::panda
