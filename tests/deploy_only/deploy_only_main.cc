// A robot-side program: it links plex::deploy alone (tests/deploy_only/CMakeLists.txt forbids
// plex::training and plex::datasets at configure time). It writes a small PLEX checkpoint,
// loads it back the way a robot would, and acts for a few steps on synthetic observations.
//
//   plex_deploy_only [CHECKPOINT_DIR]    without a directory: a tiny model written to a temp dir
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include "plex/checkpoint/checkpoint.h"
#include "plex/core/error.h"
#include "plex/deploy/controller.h"
#include "plex/models/registry.h"
#include "tests/random_observation.h"
#include "tests/tiny_configs.h"

namespace {

plex::models::ModelConfig TinyPlex() {
  plex::models::ModelConfig c;
  c.kind = "plex";
  c.hidden = 16;
  plex::testing::UseTinyImages(&c.obs, {"corner"});
  c.proprio_dim = 3;
  c.action_dim = 2;
  for (auto* t : {&c.planner, &c.executor}) {
    t->layers = 1;
    t->heads = 2;
    t->context = 4;
  }
  return c;
}

int Run(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::string dir = argc > 1 ? argv[1] : "";
  const bool own = dir.empty();
  if (own) {
    dir = (fs::temp_directory_path() / ("plex_deploy_only_" + std::to_string(::getpid()))).string();
    plex::checkpoint::SavePolicyCheckpoint(*plex::models::MakePolicy(TinyPlex()), {}, dir);
  }
  auto controller = plex::deploy::Controller::FromCheckpoint(dir);
  const auto config = plex::checkpoint::LoadCheckpointConfig(dir);
  std::mt19937 rng(1);
  const int size = config.obs.image.image_size, proprio = config.proprio_dim;
  controller.Reset(plex::testing::RandomObservation(&rng, size, proprio));
  const int steps = 6;  // more than K = 4: the history window slides
  for (int t = 0; t < steps; ++t) {
    const auto action = controller.Act(plex::testing::RandomObservation(&rng, size, proprio));
    if (static_cast<int>(action.size()) != config.action_dim) {
      std::fprintf(stderr, "deploy-only: step %d: %zu action values, the model has %d\n", t, action.size(),
                   config.action_dim);
      return 1;
    }
    for (double a : action)
      if (!std::isfinite(a)) {
        std::fprintf(stderr, "deploy-only: step %d: a non-finite action\n", t);
        return 1;
      }
  }
  std::printf("deploy-only: %d actions of %d values from %s\n", steps, config.action_dim, dir.c_str());
  if (own) fs::remove_all(dir);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "deploy-only: %s\n", plex::DescribeError(e).c_str());
    return 2;
  }
}
