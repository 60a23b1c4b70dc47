// Operational-space control of an end-effector pose (Robosuite's OSC_POSE): a 6-D action in
// [-1, 1] sets a goal pose relative to the current one (position delta scaled to +-max_dpos
// metres, rotation delta an axis-angle vector scaled to +-max_drot radians, applied in the
// world frame), and every simulation substep computes joint torques
//
//   tau = J^T [Lambda_p (kp e_p - kd v), Lambda_r (kp e_r - kd w)] + N^T M (kp_n (q0 - q) - kd_n qd)
//         + bias (gravity, Coriolis)
//
// with Lambda_p, Lambda_r the decoupled task-space inertias, kd = 2 sqrt(kp) damping_ratio,
// N = I - Jbar J the dynamically consistent nullspace projector and q0 the joint posture the
// nullspace is pulled towards. Torques are clipped to the actuators' control ranges.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <vector>

namespace plex::envs::panda {

struct OscConfig {
  double kp = 150;           // position and orientation stiffness (Robosuite's default)
  double damping_ratio = 1;  // critically damped
  double kp_null = 10;       // nullspace posture stiffness
  double max_dpos = 0.05;    // metres per action unit
  double max_drot = 0.5;     // radians per action unit
};

class OscPoseController {
 public:
  // `site`: the controlled frame; `dofs`: the arm's dof (qvel) addresses; `actuators`: one
  // torque motor (gear 1) per dof, same order.
  OscPoseController(const mjModel* m, int site, std::vector<int> dofs, std::vector<int> actuators,
                    const OscConfig& config = {});

  // The goal from an action (6 values, clipped to [-1, 1]) relative to the site's current pose
  // (kinematics of `d` must be current).
  void SetGoalFromAction(const mjData* d, const double* action6);
  // An absolute goal: position and a row-major rotation matrix.
  void SetGoal(const std::array<double, 3>& pos, const std::array<double, 9>& mat);
  // The nullspace posture (defaults to zeros; the env sets its initial joint configuration).
  void SetPosture(const std::vector<double>& q0) { posture_ = q0; }

  // Writes the torques into d->ctrl. Needs position- and velocity-dependent quantities of the
  // current state (call between mj_step1 and mj_step2).
  void Compute(const mjModel* m, mjData* d);

  const std::array<double, 3>& goal_pos() const { return goal_pos_; }
  const std::array<double, 9>& goal_mat() const { return goal_mat_; }

 private:
  int site_;
  std::vector<int> dofs_, actuators_;
  OscConfig config_;
  std::array<double, 3> goal_pos_{};
  std::array<double, 9> goal_mat_{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::vector<double> posture_;
  // scratch, sized once
  std::vector<mjtNum> jacp_, jacr_, full_m_;
};

// Robosuite's orientation error between a desired and a current rotation (row-major 3x3):
// 0.5 * sum_i current_col_i x desired_col_i; for small errors it is the axis-angle vector that
// rotates current onto desired.
std::array<double, 3> OrientationError(const std::array<double, 9>& desired, const std::array<double, 9>& current);

// The rotation angle (radians) between two rotations.
double RotationAngle(const std::array<double, 9>& a, const std::array<double, 9>& b);

}  // namespace plex::envs::panda
