// Configs of a training run (no torch): one YAML file with three sections,
//
//   model: ...   plex/models/config.h (the policy)
//   data:  ...   datasets/sampling/config.h    (which files, windows, goals, split, loader)
//   train: ...   TrainConfig below    (stage, optimiser, schedule, checkpoints)
//
// `--set key.path=value` overrides (e.g. `--set train.lr=1e-4 --set data.batch_size=32`) are
// applied to the YAML before it is read, so they go through the same strict validation.
// Stage presets: `train.stage` fills the tune styles (which parameters train) with the
// paper's choice for that stage before the file's own `train.tune` keys are read:
//   ex  encoders, embeddings and executor train; planner frozen      (weights 1/0/0)
//   pl  planner only; encoders frozen (embedding cache when possible) (weights 0/0/1)
//   ft  planner last block + final LayerNorm                          (weights 0/1/1)
//       (the variant that also tunes the executor: tune.executor: last_block)
//   bc  everything, from scratch                                      (weights 0/1/1)
#pragma once

#include <string>
#include <vector>

#include "datasets/sampling/config.h"
#include "plex/distributed/config.h"
#include "plex/models/config.h"

namespace plex::training {

struct TrainConfig {
  std::string stage = "ex";  // ex | pl | ft | bc
  models::TuneConfig tune;   // preset by stage (see above); keys given here override it
  std::string init;          // checkpoint directory to start from (PL from EX, FT from PL); "" = fresh
  double lr = 5e-4;          // AdamW, on trainable parameters only
  double weight_decay = 1e-5;
  int warmup_steps = 200;   // linear warmup from lr/warmup to lr, then constant
  double grad_clip = 0.25;  // global gradient-norm clip (<= 0: off)
  int iterations = 10;      // the paper's iterations x steps schedule
  int steps_per_iteration = 250;
  int valid_batches = 4;                 // validation batches after each iteration (0: none)
  int log_every = 10;                    // progress line and metrics row every N steps
  bool save_iterations = true;           // keep checkpoints/iter_NNN besides latest and best
  std::string embedding_cache = "auto";  // auto (when the image encoder is frozen) | on | off
  std::string cache_dir;                 // default: <run>/../cache
  int threads = 1;                       // torch intra-op threads
  std::string device = "cpu";            // cpu | cuda | cuda:N (needs a CUDA LibTorch)
  uint64_t seed = 0;                     // dropout stream (parameter init and crops: model.seed; batches: data.seed)
  distributed::DistributedConfig distributed;  // backend and timeouts when launched as several processes

  template <class A>
  void Serialize(A* a) {
    a->Visit("stage", &stage, {"ex", "pl", "ft", "bc"});
    a->Visit("tune", &tune);
    a->Visit("init", &init);
    a->Visit("lr", &lr, Above(0));
    a->Visit("weight_decay", &weight_decay, AtLeast(0));
    a->Visit("warmup_steps", &warmup_steps, AtLeast(0));
    a->Visit("grad_clip", &grad_clip);
    a->Visit("iterations", &iterations, AtLeast(1));
    a->Visit("steps_per_iteration", &steps_per_iteration, AtLeast(1));
    a->Visit("valid_batches", &valid_batches, AtLeast(0));
    a->Visit("log_every", &log_every, AtLeast(1));
    a->Visit("save_iterations", &save_iterations);
    a->Visit("embedding_cache", &embedding_cache, {"auto", "on", "off"});
    a->Visit("cache_dir", &cache_dir);
    a->Visit("threads", &threads, AtLeast(1));
    a->Visit("device", &device);  // cpu | cuda | cuda:N (Check)
    a->Visit("seed", &seed);
    a->Visit("distributed", &distributed);
  }
  void Check(ConfigChecker* c) const;
  // A train config as it sits in a run config: keys are named train.*.
  void Validate(const std::string& where) const;
};

// The paper's tune styles for a stage (ex | pl | ft | bc).
models::TuneConfig StageTune(const std::string& stage);

struct RunConfig {
  models::ModelConfig model;
  datasets::SamplerConfig data;
  TrainConfig train;

  template <class A>
  void Serialize(A* a) {
    a->Visit("model", &model);
    a->Visit("data", &data);
    a->Visit("train", &train);
  }
  // Each section's own checks (through Serialize), then that they agree (window vs context,
  // lookahead).
  void Check(ConfigChecker* c) const;
  void Validate(const std::string& where) const;
};

// Reads a run YAML with `key.path=value` overrides applied first; errors name the file (or
// "--set key=value") and the key. The result is validated.
RunConfig LoadRunConfig(const std::string& file, const std::vector<std::string>& overrides = {});
// The same from YAML text (experiment files build stage configs in code); `origin` names it.
RunConfig ParseRunConfig(const std::string& yaml, const std::string& origin,
                         const std::vector<std::string>& overrides = {});

}  // namespace plex::training
