#include "envs/registry.h"

#include <sstream>

#include "envs/sawyer/sawyer_env.h"
#include "envs/sawyer/tasks.h"
#include "plex/core/error.h"

namespace plex::envs {
namespace {

const sawyer::TaskEntry& RequireSawyer(const std::string& name) {
  const sawyer::TaskEntry* e = sawyer::FindTask(name);
  if (!e) throw plex::UserError("unknown task '" + name + "' (see `plex envs list`)");
  return *e;
}

bool IsTest(const std::string& name) {
  for (const auto& t : sawyer::Ml45TestTasks())
    if (t == name) return true;
  return false;
}

}  // namespace

std::vector<TaskListing> ListTasks() {
  std::vector<TaskListing> out;
  for (const auto& e : sawyer::Tasks()) out.push_back({"sawyer", e.name, IsTest(e.name) ? "test" : "train", e.description});
  return out;
}

std::vector<std::string> ResolveTasks(const std::string& selector) {
  std::vector<std::string> out;
  if (selector == "all") {
    for (const auto& t : ListTasks()) out.push_back(t.name);
    return out;
  }
  if (selector == "ml45-test") return sawyer::Ml45TestTasks();
  if (selector == "ml45-train") return sawyer::Ml45TrainTasks();
  std::stringstream ss(selector);
  std::string name;
  while (std::getline(ss, name, ',')) {
    if (name.empty()) continue;
    RequireSawyer(name);
    out.push_back(name);
  }
  if (out.empty()) throw plex::UserError("no tasks selected by '" + selector + "'");
  return out;
}

std::unique_ptr<Env> MakeEnv(const EnvConfig& config) {
  const auto& e = RequireSawyer(config.task);
  return std::make_unique<sawyer::SawyerEnv>(e.make_task(), config);
}

std::unique_ptr<Expert> MakeExpert(const std::string& task) { return RequireSawyer(task).make_expert(); }

}  // namespace plex::envs
