// What every suite's task has: its objects as MJCF, id lookups once compiled, the reset
// distribution, the success criterion and the reward. Each suite's Task (sawyer/task.h,
// panda/task.h) adds its scene settings (Info()) and its observation of the objects.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/core/env.h"
#include "envs/core/rng.h"
#include "envs/core/scene.h"

namespace plex::envs {

class TaskBase {
 public:
  virtual ~TaskBase() = default;
  // MJCF inside <worldbody>: bodies, joints, geoms, sites. Keep scenes lean: primitive geoms,
  // few of them, so 84x84 rendering stays fast.
  virtual std::string WorldXml() const = 0;
  // MJCF at the top level after <worldbody> (<equality>, <contact>, <tendon>, ...).
  virtual std::string ExtraXml() const { return ""; }
  // Called once after compiling: look up and cache ids.
  virtual void Bind(Scene& s) = 0;
  // Samples the episode from `rng` (objects, goal) and writes it into the scene; the suite then
  // runs mj_forward and its settling steps.
  virtual void Reset(Scene& s, Rng& rng) = 0;
  virtual bool Success(const Scene& s) const = 0;
  // Sparse by default: 1 on success steps (PLEX does not use rewards; tasks may shape).
  virtual double Reward(const Scene& s) const { return Success(s) ? 1.0 : 0.0; }
};

// The full MJCF of a task's scene: the suite's head (up to the open <worldbody>), the task's
// world, the suite's tail (actuators, equalities) and the task's extra MJCF.
std::string TaskSceneXml(const std::string& head, const TaskBase& task, const std::string& tail);

// One line of a suite's task table (envs/<suite>/tasks.cc).
template <typename TaskT>
struct TaskEntryOf {
  std::string name;
  std::string description;
  std::unique_ptr<TaskT> (*make_task)();
  std::unique_ptr<Expert> (*make_expert)();
};

// The entry named `name`, or nullptr.
template <typename Entry>
const Entry* FindEntry(const std::vector<Entry>& table, const std::string& name) {
  for (const auto& e : table)
    if (e.name == name) return &e;
  return nullptr;
}

}  // namespace plex::envs
