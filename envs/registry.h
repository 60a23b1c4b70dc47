// Every task of every suite, by name: what `plex envs list` prints and what MakeEnv builds.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/core/env.h"

namespace plex::envs {

struct TaskListing {
  std::string suite;  // "sawyer"
  std::string name;   // e.g. "door-lock"
  std::string split;  // "test" (ML45 target task) or "train"
  std::string description;
};

std::vector<TaskListing> ListTasks();

// Task names for a selector: a comma-separated list of names, "ml45-train", "ml45-test" or
// "all". Unknown names are an error that lists the closest valid ones.
std::vector<std::string> ResolveTasks(const std::string& selector);

// Builds the environment of config.task; unknown tasks are a plex::UserError.
std::unique_ptr<Env> MakeEnv(const EnvConfig& config);
std::unique_ptr<Expert> MakeExpert(const std::string& task);

}  // namespace plex::envs
