// A task of the Sawyer-style suite: its objects (MJCF), reset distribution, success criterion,
// reward and scripted expert. The suite (sawyer_env.h) owns the arm, table, cameras, control
// and observation layout; a task only adds what is on the table.
//
// State layout (39-D, Meta-World's): hand xyz (0:3), finger opening (3), object 1 pos + quat
// (4:11), object 2 pos + quat (11:18, zeros if absent), the previous step's first 18 dims
// (18:36), goal xyz (36:39). Tasks fill objects and goal; the suite does the rest.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "envs/core/env.h"
#include "envs/core/mujoco_util.h"
#include "envs/core/rng.h"
#include "envs/core/scene.h"
#include "envs/core/task_base.h"

namespace plex::envs::sawyer {

struct TaskInfo {
  Vec3 hand_init{0, 0.6, 0.2};
  // the mocap target (= the tcp between the fingertips) is clipped to this box; Meta-World's box
  // (z 0.05..0.5) bounds its hand body, about 5 cm above the fingertips, so ours starts at z 0
  Vec3 hand_low{-0.5, 0.40, 0.0};
  Vec3 hand_high{0.5, 1.0, 0.45};
};

// Objects for the state vector: object 1 and object 2, each position + quaternion (w,x,y,z).
struct ObjectState {
  Vec3 pos1{0, 0, 0};
  Quat quat1{0, 0, 0, 0};
  Vec3 pos2{0, 0, 0};
  Quat quat2{0, 0, 0, 0};
};

// Object 1 (and optionally object 2) as the pose of a body.
inline ObjectState BodyObjects(const Scene& s, int body1, int body2 = -1) {
  ObjectState o;
  o.pos1 = s.BodyPos(body1);
  o.quat1 = s.BodyQuat(body1);
  if (body2 >= 0) {
    o.pos2 = s.BodyPos(body2);
    o.quat2 = s.BodyQuat(body2);
  }
  return o;
}

// A TaskBase (core/task_base.h) plus the hand's box and the state's objects and goal. Note: a
// jointless body is welded to the world, so MuJoCo's parent-child filter does not stop its geoms
// touching a moving child (a drawer in its cabinet): use contype/conaffinity bits or
// <contact><exclude> for those.
class Task : public TaskBase {
 public:
  virtual TaskInfo Info() const { return {}; }
  virtual ObjectState Objects(const Scene& s) const = 0;
  virtual Vec3 Goal(const Scene& s) const = 0;
};

// The observation's state as named fields, for experts.
struct StateView {
  explicit StateView(const std::vector<double>& state);
  Vec3 hand;
  double opening;
  Vec3 pos1;
  Quat quat1;
  Vec3 pos2;
  Quat quat2;
  Vec3 goal;
};

// Meta-World's expert building block: delta = p * (target - hand), clipped to [-1, 1] by the
// suite, plus a gripper effort (-1 open, +1 close).
std::vector<double> MoveTo(const Vec3& hand, const Vec3& target, double p, double grip);

// A stateless expert written as a function of the observation's state (Meta-World style).
class FunctionExpert : public Expert {
 public:
  using Fn = std::vector<double> (*)(const StateView&);
  explicit FunctionExpert(Fn fn) : fn_(fn) {}
  std::vector<double> Act(const Observation& obs) override { return fn_(StateView(obs.state)); }

 private:
  Fn fn_;
};

using TaskEntry = TaskEntryOf<Task>;

}  // namespace plex::envs::sawyer
