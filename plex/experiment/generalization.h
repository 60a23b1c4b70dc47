// The paper's Meta-World generalisation experiment (section 4.1, Figure 2) on our
// Meta-World-style suite:
//
//   data    video demos of the 45 ML45 train tasks (MTVD), noisy play on the 5 target tasks
//           (VMT, noise std 1.0), 10 full demos per target task (TTD)
//   EX      executor + encoders pretrained on the play data (grounded loss)
//   PL      planner pretrained from EX on the video demos (future loss; cached embeddings);
//           goals from the window's own trajectory (sampler.goal_source: same, as the
//           authors' sampler does for video data)
//   per target task and seed:
//     ex_zero_shot    EX alone, the goal image's embedding as the target of every step
//     plex_zero_shot  EX + PL, no target-task data
//     plex_ft_video   PL's planner last block finetuned on the 10 demos as video only
//     plex_ft_full    the same on the 10 full demos (0/1/1: predicted + future losses), with
//                     the executor's last block and action head (ft_full_executor)
//     plex_bc         PLEX trained from scratch on the 10 full demos
//   EX hands its latest checkpoint to PL, PL its latest to finetuning (handoff); finetuning
//   evaluates after every iteration and reports the best iteration (the paper's protocol);
//   results over seeds as mean and 95% interval, with paired comparisons (PLEX zero-shot vs
//   EX-only, FT video vs EX-only, FT full vs FT video).
//
// Every stage writes into <out>; a rerun skips what is complete (data files, finished runs,
// recorded evaluations), so an interrupted experiment continues where it stopped.
#pragma once

#include <string>
#include <vector>

#include "datasets/sampling/config.h"
#include "plex/eval/evaluator.h"
#include "plex/experiment/results.h"
#include "plex/models/config.h"
#include "plex/training/config.h"

namespace plex::experiment {

struct GeneralizationData {
  std::string video_tasks = "ml45-train";  // MTVD tasks
  std::string target_tasks = "ml45-test";  // held-out target tasks
  int video_episodes = 100;                // per video task (paper 100)
  int play_episodes = 75;                  // per target task (paper 75)
  double play_noise_std = 1.0;
  int target_episodes = 10;  // TTD per target task
  // Validation episodes, generated separately (their own seed) so that training uses every
  // play / video episode above: they feed the held-out losses and the diagnostics of EX and
  // PL. 0: no separate set; the pretraining data is then split by sampler.valid_fraction
  // (plex-cpp's earlier protocol).
  int play_valid_episodes = 5;   // per target task
  int video_valid_episodes = 2;  // per video task
  int image_size = 84;
  std::vector<std::string> cameras{"corner"};
  uint64_t seed = 0;
  int threads = 0;            // 0: every core
  int max_episode_steps = 0;  // 0: the suite's horizon (tests use short episodes)
  template <class A>
  void Serialize(A* a) {
    a->Visit("video_tasks", &video_tasks);
    a->Visit("target_tasks", &target_tasks);
    a->Visit("video_episodes", &video_episodes, AtLeast(1));
    a->Visit("play_episodes", &play_episodes, AtLeast(1));
    a->Visit("play_noise_std", &play_noise_std);
    a->Visit("target_episodes", &target_episodes, AtLeast(1));
    a->Visit("play_valid_episodes", &play_valid_episodes, AtLeast(0));
    a->Visit("video_valid_episodes", &video_valid_episodes, AtLeast(0));
    a->Visit("image_size", &image_size);
    a->Visit("cameras", &cameras);
    a->Visit("seed", &seed);
    a->Visit("threads", &threads);
    a->Visit("max_episode_steps", &max_episode_steps);
  }
};

struct GeneralizationConfig {
  std::vector<uint64_t> seeds{0, 1, 2};
  // subset of ex_zero_shot, plex_zero_shot, plex_ft_video, plex_ft_full, plex_bc
  std::vector<std::string> conditions{"ex_zero_shot", "plex_zero_shot", "plex_ft_video", "plex_ft_full", "plex_bc"};
  GeneralizationData data;
  models::ModelConfig model;
  datasets::SamplerConfig sampler;  // windows, goals, batch, loader; `datasets` is filled per stage
  training::TrainConfig ex, pl, ft, bc;
  eval::EvalConfig eval;  // `task` and `goal_demos` are filled per task
  int eval_every = 1;     // finetuning / BC: evaluate after every N iterations
  // The checkpoint EX hands to PL and PL to finetuning, and the one evaluated zero-shot:
  // latest (the reference's hand-off; the paper evaluates zero-shot at the end of
  // pretraining) | best (lowest validation loss).
  std::string handoff = "latest";
  // FT and BC train on every target demo (as the authors' finetuning script); false: hold out
  // sampler.valid_fraction of them for a validation loss (plex-cpp's earlier protocol).
  bool finetune_on_all_demos = true;
  // plex_ft_full: what the executor tunes besides the planner's last block. last_block: its
  // last block + final LayerNorm + action head (paper section 4.1, about 11% of the paper
  // instance); none: the planner only, like plex_ft_video.
  std::string ft_full_executor = "last_block";

  GeneralizationConfig();  // stage presets (train.stage and tune) for ex, pl, ft, bc
  template <class A>
  void Serialize(A* a) {
    a->Visit("seeds", &seeds, Required());
    a->Visit("conditions", &conditions,
             OneOf({"ex_zero_shot", "plex_zero_shot", "plex_ft_video", "plex_ft_full", "plex_bc"}));
    a->Visit("data", &data);
    a->Visit("model", &model);
    a->Visit("sampler", &sampler);
    a->Visit("ex", &ex);
    a->Visit("pl", &pl);
    a->Visit("ft", &ft);
    a->Visit("bc", &bc);
    // task and goal_demos are filled per task: Evaluate checks each evaluation's copy
    a->Visit("eval", &eval, CheckedIf(false));
    a->Visit("eval_every", &eval_every, AtLeast(1));
    a->Visit("handoff", &handoff, {"latest", "best"});
    a->Visit("finetune_on_all_demos", &finetune_on_all_demos);
    a->Visit("ft_full_executor", &ft_full_executor, {"last_block", "linear_probe", "all", "none"});
  }
  void Check(ConfigChecker* c) const;
  // The whole experiment file: keys are named as in it (model.*, ex.*, sampler.*, ...).
  void Validate(const std::string& where) const;
};

GeneralizationConfig LoadGeneralizationConfig(const std::string& file, const std::vector<std::string>& overrides = {});

// Runs (or resumes) the whole experiment in `out`; returns the per-run rows. Writes
// <out>/results_runs.csv, results.csv, results.md and results.png.
std::vector<ResultRow> RunGeneralization(const GeneralizationConfig& config, const std::string& out);

}  // namespace plex::experiment
