// Every task of every suite, by name: what `plex envs list` prints and what MakeEnv builds.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/core/env.h"

namespace plex::envs {

struct TaskListing {
  std::string suite;  // "sawyer" | "panda"
  std::string name;   // e.g. "door-lock", "Lift"
  std::string split;  // sawyer: "test" (ML45 target task) or "train"; panda: "-"
  std::string description;
};

std::vector<TaskListing> ListTasks();

// Task names for a selector: a comma-separated list of names, "ml45-train", "ml45-test", a
// suite ("sawyer", "panda") or "all". Unknown names are an error.
std::vector<std::string> ResolveTasks(const std::string& selector);

// Builds the environment of config.task; unknown tasks are a plex::UserError.
std::unique_ptr<Env> MakeEnv(const EnvConfig& config);
// The task's scripted expert (sawyer) or human-like demonstrator (panda).
std::unique_ptr<Expert> MakeExpert(const std::string& task);
// The suite a task belongs to.
std::string SuiteOf(const std::string& task);
// The MJCF an environment was compiled from (datasets store it as model_file).
std::string SceneXmlOf(const Env& env);

}  // namespace plex::envs
