// The paper's positional-encoding ablation (section 4.2, Figure 3) on a Robosuite-style suite:
// per task and number of target-task demos |TTD|, train from scratch in BC mode and compare
//
//   plex_rel            PLEX, relative positional encoding (planner and executor)
//   plex_abs            PLEX, absolute positional encoding
//   dt_global           Decision Transformer, global timestep encoding, returns masked
//   dt_global_returns   the same conditioned on returns-to-go
//
// Protocol:
//   data    one file of `data.demos` noise-free expert demos per task (gen-data kind target,
//           suite `data.suite`), generated once. Demos 0 .. max(ttd_sizes)-1 are the training
//           pool, the next eval.goal_demos_count ones the evaluation goals.
//   runs    per (seed, task, n, variant): BC from scratch on the first n demos of the file
//           (split: file with mask/train = every demo, max_per_task n: the subsets are nested
//           and the same for every seed and variant), evaluated in closed loop after every
//           eval_every iterations; the best evaluated iteration is the run's success (the
//           paper's protocol). Goal images: first-success frames of the goal demos.
//   returns dt_global_returns trains on returns-to-go under sampler.reward_type and
//           sampler.return_discount (datasets/io/returns.h; default the reference's: sparse -1/0
//           rewards from the success flags, discount 0.999 with its absorbing tail), divided by
//           sampler.return_scale. At evaluation each episode starts from its own target
//           (target_return_mode demo_range, the reference's: uniform in [min, max] of the
//           returns of the run's n training demos, drawn from the episode's seed; best_demo:
//           the highest of them; fixed: target_return), updated after every step by the same
//           convention. The other variants do not read returns: their sampler keeps the
//           returns defaults, so their runs do not depend on these keys.
//
// Outputs in <out>: data/<task>.hdf5, seed_<s>/<task>/n<n>/<variant>/ (the trainer's run
// directory, eval_iter_NNN.csv, done.json), results_runs.csv (every run), results.csv and
// results.md (per task, n and variant: mean success over seeds with a 95% interval) and
// results.png (one panel per task: success against |TTD|, one line per variant). A rerun skips
// every finished run; a finished run made with another config is an error.
#pragma once

#include <string>
#include <vector>

#include "datasets/sampling/config.h"
#include "plex/eval/evaluator.h"
#include "plex/experiment/results.h"
#include "plex/models/config.h"
#include "plex/training/config.h"

namespace plex::experiment {

struct AblationData {
  std::string suite = "sawyer";  // gen-data suite: sawyer | panda (when registered)
  int demos = 85;                // per task; >= max(ttd_sizes) + eval.goal_demos_count
  std::vector<std::string> cameras{"corner"};
  // dataset keys (datasets::DatasetConfig), one image key per camera: empty = <camera>_image
  // (gen-data's); proprio empty = the store's default (proprio); Robosuite-style files:
  // robot0_eef_pos, robot0_eef_quat, robot0_gripper_qpos
  std::vector<std::string> image_keys;
  std::vector<std::string> proprio_keys;
  int image_size = 84;
  int max_episode_steps = 0;  // 0: the suite's horizon
  uint64_t seed = 0;
  int threads = 0;  // 0: every core
  template <class A>
  void Serialize(A* a) {
    a->Visit("suite", &suite);
    a->Visit("demos", &demos);  // enough for the ttd sizes and the goals (AblationConfig::Check)
    a->Visit("cameras", &cameras, Required());
    a->Visit("image_keys", &image_keys);  // empty or one per camera (AblationConfig::Check)
    a->Visit("proprio_keys", &proprio_keys);
    a->Visit("image_size", &image_size);
    a->Visit("max_episode_steps", &max_episode_steps);
    a->Visit("seed", &seed);
    a->Visit("threads", &threads);
  }
};

struct AblationConfig {
  std::vector<uint64_t> seeds{0, 1, 2};
  std::vector<std::string> tasks{"Lift", "PickPlaceCan", "NutAssemblySquare"};
  std::vector<int> ttd_sizes{5, 10, 25, 50, 75};
  // subset of plex_rel, plex_abs, dt_global, dt_global_returns
  std::vector<std::string> variants{"plex_rel", "plex_abs", "dt_global", "dt_global_returns"};
  AblationData data;
  // the variant sets planner/executor position (plex) and position global +
  // condition_on_returns (dt); everything else is taken as given
  models::ModelConfig plex_model;
  models::ModelConfig dt_model;
  datasets::SamplerConfig sampler;  // lookahead is set per variant (plex: model.lookahead, dt: 0)
  training::TrainConfig train;      // stage bc
  eval::EvalConfig eval;            // task, goal_demos, seed and the return keys filled per run
  int eval_every = 1;
  // dt_global_returns' evaluation targets: demo_range (uniform in [min, max] of the n training
  // demos' returns, per episode) | best_demo (their max, every episode) | fixed (target_return)
  std::string target_return_mode = "demo_range";
  double target_return = 0;  // reward units, under sampler.reward_type; only with fixed

  // stage preset, DT defaults (kind dt, global positions, 4 layers), the reference's returns
  // (sampler.reward_type sparse, sampler.return_discount 0.999: its scripts/exps_on_RR.py)
  AblationConfig();
  template <class A>
  void Serialize(A* a) {
    a->Visit("seeds", &seeds, Required());
    a->Visit("tasks", &tasks, Required());
    a->Visit("ttd_sizes", &ttd_sizes, Required() & AtLeast(1));
    a->Visit("variants", &variants, Required() & OneOf({"plex_rel", "plex_abs", "dt_global", "dt_global_returns"}));
    a->Visit("data", &data);
    // checked as each variant derives them (AblationModel: the data's cameras and image size)
    a->Visit("plex_model", &plex_model, CheckedIf(false));
    a->Visit("dt_model", &dt_model, CheckedIf(false));
    a->Visit("sampler", &sampler);
    a->Visit("train", &train);
    // task, goal_demos, seed and the return keys are filled per run: Evaluate checks each copy
    a->Visit("eval", &eval, CheckedIf(false));
    a->Visit("eval_every", &eval_every, AtLeast(1));
    a->Visit("target_return_mode", &target_return_mode, {"demo_range", "best_demo", "fixed"});
    a->Visit("target_return", &target_return);
  }
  void Check(ConfigChecker* c) const;
  // The whole experiment file: keys are named as in it (plex_model.*, train.*, sampler.*, ...).
  void Validate(const std::string& where) const;
  int max_ttd() const;
};

AblationConfig LoadAblationConfig(const std::string& file, const std::vector<std::string>& overrides = {});

// The model of a variant: plex_model or dt_model with the variant's positions and returns.
models::ModelConfig AblationModel(const AblationConfig& config, const std::string& variant);

// The training data of a run: the first n demos of <out>/data/<task>.hdf5.
datasets::DatasetConfig AblationDataset(const AblationConfig& config, const std::string& out, const std::string& task,
                                        int n);

// The returns of demos 0 .. n-1 of a task's data file (their returns-to-go at step 0, reward
// units) under sampler.reward_type / return_discount, the tail's bounds over every demo of the
// file, as the run's sampler computes them.
std::vector<double> AblationDemoReturns(const AblationConfig& config, const std::string& file, int n);

// The evaluation config of a run: cfg.eval with the task, seeds, goal demos and, for a
// returns-conditioned variant, the return convention and target of target_return_mode.
eval::EvalConfig AblationEval(const AblationConfig& config, const std::string& out, const std::string& task, int n,
                              const std::string& variant, uint64_t seed);

// Runs (or resumes) the whole ablation in `out`; returns one row per (seed, task, n, variant)
// with ResultRow::demos = n and condition = the variant. With `finished_only` nothing is
// generated or trained: the results files are written from the runs already finished (an
// experiment in progress, or one that other processes share out with `--set seeds=[S]`).
std::vector<ResultRow> RunAblation(const AblationConfig& config, const std::string& out, bool finished_only = false);

}  // namespace plex::experiment
