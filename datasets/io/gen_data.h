// `plex gen-data`: the paper's three data categories from our task suites, one Robomimic file
// per task (docs/datasets.md: how the authors made their Meta-World data).
//
//   video   noise-free expert episodes (MTVD; the paper: 100 per ML45 train task)
//   play    noisy visuomotor episodes, noise std 1.0 per action dim (VMT; 75 per target task)
//   target  noise-free expert episodes of the target tasks (TTD; 100 per target task)
//
// An episode ends after 10 consecutive success steps or at the horizon; failures are kept.
// Step t stores the observation the action was chosen from (obs/<camera>_image RGB uint8,
// obs/proprio, obs/state, states = the simulator state), the action, reward, done (1 on the
// last step) and the success flag; next_obs/ holds the observation after the action.
// Episode i of task t uses EpisodeSeed(seed, "<kind>:<t>", i), so files do not depend on the
// thread count, and play and target episodes of a task start from different states.
// Files are written under a temporary name and renamed when complete; an existing final file
// is skipped (resume) if it was made with the same settings, and an error otherwise.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace plex::datasets {

struct GenDataOptions {
  std::string suite = "sawyer";  // sawyer | panda; every task must belong to it
  std::string tasks = "reach";   // names (comma-separated), ml45-train, ml45-test, all
  std::string kind = "video";    // video | play | target
  int episodes = 100;
  double noise_std = -1;  // < 0: the kind's default (play 1.0 as the reference code;
                          //   the paper's text says 0.5; otherwise 0)
  uint64_t seed = 0;
  std::string out_dir;
  int threads = 0;  // 0: every core
  int image_size = 84;
  std::vector<std::string> cameras;  // empty: the suite's default views
  int max_episode_steps = 0;         // 0: the suite's horizon (500)
  double valid_fraction = 0.1;       // mask/train and mask/valid, split seeded by `seed`
  int gzip = 4;
  bool next_obs = true;
  bool progress = true;  // progress bar on stderr
  // One rank of a data-parallel job (`plex gen-data --nproc N`): this process writes the files
  // of tasks j with j % shard_count == shard_rank (in the selection's order). Every file depends
  // only on its task, so the ranks together write what one process would.
  int shard_rank = 0;
  int shard_count = 1;
};

struct GenDataReport {
  std::vector<std::string> written, skipped;  // file paths
  int64_t episodes = 0, steps = 0, successes = 0;
  double seconds = 0;
};

GenDataReport GenerateData(const GenDataOptions& options);

// `key` is "<kind>:<task>".
uint64_t EpisodeSeed(uint64_t seed, const std::string& key, int episode);
// The version string gen-data records in env_args.env_version.
const char* SuiteVersion(const std::string& suite = "sawyer");

}  // namespace plex::datasets
