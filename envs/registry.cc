#include "envs/registry.h"

#include <sstream>

#include "envs/core/mujoco_env.h"
#include "envs/panda/panda_env.h"
#include "envs/panda/tasks.h"
#include "envs/sawyer/sawyer_env.h"
#include "envs/sawyer/tasks.h"
#include "plex/core/error.h"

namespace plex::envs {
namespace {

bool IsTest(const std::string& name) {
  for (const auto& t : sawyer::Ml45TestTasks())
    if (t == name) return true;
  return false;
}

void RequireKnown(const std::string& name) {
  if (!sawyer::FindTask(name) && !panda::FindTask(name))
    throw plex::UserError("unknown task '" + name + "' (see `plex envs list`)");
}

}  // namespace

std::vector<TaskListing> ListTasks() {
  std::vector<TaskListing> out;
  for (const auto& e : sawyer::Tasks())
    out.push_back({"sawyer", e.name, IsTest(e.name) ? "test" : "train", e.description});
  for (const auto& e : panda::Tasks()) out.push_back({"panda", e.name, "-", e.description});
  return out;
}

std::string SuiteOf(const std::string& task) {
  if (sawyer::FindTask(task)) return "sawyer";
  if (panda::FindTask(task)) return "panda";
  RequireKnown(task);
  return "";
}

std::vector<std::string> ResolveTasks(const std::string& selector) {
  std::vector<std::string> out;
  if (selector == "all" || selector == "sawyer" || selector == "panda") {
    for (const auto& t : ListTasks())
      if (selector == "all" || t.suite == selector) out.push_back(t.name);
    return out;
  }
  if (selector == "ml45-test") return sawyer::Ml45TestTasks();
  if (selector == "ml45-train") return sawyer::Ml45TrainTasks();
  std::stringstream ss(selector);
  std::string name;
  while (std::getline(ss, name, ',')) {
    if (name.empty()) continue;
    RequireKnown(name);
    out.push_back(name);
  }
  if (out.empty()) throw plex::UserError("no tasks selected by '" + selector + "'");
  return out;
}

std::unique_ptr<Env> MakeEnv(const EnvConfig& config) {
  if (const auto* e = panda::FindTask(config.task)) return std::make_unique<panda::PandaEnv>(e->make_task(), config);
  RequireKnown(config.task);
  return std::make_unique<sawyer::SawyerEnv>(sawyer::FindTask(config.task)->make_task(), config);
}

std::unique_ptr<Expert> MakeExpert(const std::string& task) {
  if (const auto* e = panda::FindTask(task)) return e->make_expert();
  RequireKnown(task);
  return sawyer::FindTask(task)->make_expert();
}

std::string SceneXmlOf(const Env& env) {
  if (const auto* m = dynamic_cast<const MujocoEnv*>(&env)) return m->scene_xml();
  return "";
}

}  // namespace plex::envs
