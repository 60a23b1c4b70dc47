// Expert rollouts as the paper's data protocol runs them: optional Gaussian action noise
// (clipped to +-(1 - 1e-5)), the episode ends after `stop_after_success` consecutive success
// steps or at the horizon, failures are kept. Used by `plex envs check`, videos and gen-data.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "envs/core/env.h"

namespace plex::envs {

struct RolloutOptions {
  double noise_std = 0.0;
  int stop_after_success = 10;  // consecutive success steps that end an episode (0: never)
  int success_hold = 5;         // an episode succeeds when the flag holds this many steps in a row
};

struct EpisodeStats {
  bool success = false;
  int length = 0;          // steps taken
  int first_success = -1;  // first step (1-based) with the success flag, -1 if never
};

// One step as recorded: the observation the action was chosen from, the action sent, and what
// came back.
struct RecordedStep {
  const Observation* obs;
  const std::vector<double>* action;
  const StepResult* result;
};

// Runs one episode with `seed` for the environment and a noise generator derived from it.
EpisodeStats RunExpertEpisode(Env& env, Expert& expert, uint64_t seed, const RolloutOptions& options,
                              const std::function<void(const RecordedStep&)>& on_step = nullptr);

}  // namespace plex::envs
