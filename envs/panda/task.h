// A task of the Panda-style suite (Robosuite design, our own MJCF): what is on the table, the
// reset distribution, the success criterion and the task's `object` observation. The suite
// (panda_env.h) owns the arm, gripper, table, cameras, OSC control and observation layout.
//
// State layout (what experts read; task-dependent size 17 + ObjectDim()):
//   0:3   eef (tcp) position            3:7   eef quaternion (w, x, y, z; MuJoCo order)
//   7     gripper opening in [0, 1]      8:10  gripper_qpos (finger joints; ~+-0.04 open)
//   10:17 arm joint positions            17:   the task's object vector (Objects())
// Proprio (robot0_eef_pos, robot0_eef_quat x-y-z-w as Robosuite stores it, robot0_gripper_qpos).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/core/env.h"
#include "envs/core/mujoco_util.h"
#include "envs/core/rng.h"
#include "envs/core/scene.h"
#include "envs/core/task_base.h"

namespace plex::envs::panda {

inline constexpr int kObjectOffset = 17;  // where Objects() starts in the state vector

struct TaskInfo {
  // table: top surface height and half extents (x away from the robot, y to its left)
  double table_top = 0.8;
  double table_half_x = 0.4;
  double table_half_y = 0.4;
  bool table = true;
  // evaluation horizon (Robosuite's PLEX runs: 700)
  int horizon = 700;
};

// A TaskBase (core/task_base.h; sparse reward as Robosuite's reward_shaping=False) plus the
// table settings and the `object` vector.
class Task : public TaskBase {
 public:
  virtual TaskInfo Info() const { return {}; }
  virtual int ObjectDim() const = 0;
  // Robosuite-style `object` observation: object poses, targets, relative positions.
  virtual std::vector<double> Objects(const Scene& s) const = 0;
};

using TaskEntry = TaskEntryOf<Task>;

// True when both finger pads touch a geom of `body` (Robosuite's _check_grasp).
bool Grasping(const Scene& s, int body);
// True when any geom of body a touches any geom of body b.
bool Touching(const Scene& s, int body_a, int body_b);

// The observation's state as named fields, for experts.
struct StateView {
  explicit StateView(const std::vector<double>& state);
  Vec3 eef;
  Quat eef_quat;
  double opening = 1;
  std::vector<double> objects;  // the task's Objects()
  Vec3 Obj(int offset) const { return {objects.at(offset), objects.at(offset + 1), objects.at(offset + 2)}; }
  // object quaternions are stored as Robosuite does (x, y, z, w); returned as (w, x, y, z)
  Quat ObjQuat(int offset) const {
    return {objects.at(offset + 3), objects.at(offset), objects.at(offset + 1), objects.at(offset + 2)};
  }
};

// Appends a body's position and its quaternion as Robosuite stores it (x, y, z, w).
void AppendPose(const Scene& s, int body, std::vector<double>* out);
// Appends b - a.
void AppendDelta(const Vec3& a, const Vec3& b, std::vector<double>* out);

// Yaw of a body about world z from its quaternion (w, x, y, z), for objects resting upright.
double Yaw(const Quat& q);
// Angle wrapped to (-pi, pi].
double WrapAngle(double a);
// The yaw of a square object (a cube, a square nut) nearest to `current` among its
// quarter-turn symmetries.
double NearestQuarterYaw(double object_yaw, double current);

}  // namespace plex::envs::panda
