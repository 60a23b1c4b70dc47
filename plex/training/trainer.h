// The trainer every stage and baseline goes through (docs/training.md, after the
// paper's training stages): AdamW over the trainable parameters, linear warmup then constant LR,
// gradient-norm clipping, `iterations x steps_per_iteration` optimiser steps with a
// validation loss after each iteration, checkpoints and metrics.
//
// Run directory:
//   config.yaml            the resolved RunConfig (after --set overrides and stage presets)
//   run.json               library version, command, datasets with content hashes, start time
//   metrics.csv / .json    one row per log_every steps (train) and per iteration (valid)
//   loss.png               training and validation loss curves
//   checkpoints/latest     after every iteration, with optimizer.pt, rng.pt and trainer.json
//                          (what --resume needs)
//   checkpoints/best       lowest validation loss, or highest evaluation score when the
//                          iteration callback returns one
//   checkpoints/iter_NNN   every iteration (train.save_iterations)
//   diagnostics.json       the last validation's diagnostics (IterationReport::diagnostics):
//                          whether the executor infers actions better than a constant and the
//                          planner predicts better than copying the current embedding
//
// Determinism: batch i is a function of (data.seed, i) whatever the loader's thread count;
// dropout draws from torch's default generator, the crops from the encoder's own generators;
// all of them are saved in optimizer.pt, rng.pt and trainer.json. A run interrupted anywhere
// and resumed from `latest` ends, on CPU, with exactly the weights of an uninterrupted run.
//
// Process settings: the trainer leaves torch's and OpenBLAS's thread counts and the allocator
// as it finds them; the program applies train.threads with plex::ConfigureProcess
// (plex/models/process.h) before it constructs a Trainer (plex train, the experiment mains,
// bench_training, the test main).
//
// Data parallelism (docs/distributed.md): with TrainerOptions::group, each of the N processes
// trains on its shard of every batch (data.batch_size is the global batch), losses are
// normalised by the global number of positions, gradients are summed over ranks before the
// clip and the step, and the parameters follow the one-process run. Rank 0 alone prepares the
// run directory and writes config, metrics, plots and checkpoints; every rank reads the
// checkpoint it resumes from, at any world size.
//
// Mixed batches: samples without actions (video-only data) are left out of the action losses
// (Batch::action_valid); a batch with no actions at all skips the executor passes.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "datasets/sampling/sampler.h"
#include "plex/checkpoint/checkpoint.h"
#include "plex/training/config.h"

namespace plex::distributed {
class Group;
}

namespace plex::training {

struct IterationReport {
  int iteration = 0;        // 1-based
  int64_t step = 0;         // optimiser steps so far
  double train_loss = 0;    // mean total loss over the iteration's steps
  double valid_loss = NAN;  // NaN without validation
  std::map<std::string, double> valid_terms;
  // What the validation windows say about each link (empty without validation):
  //   action_mse, action_const_mse (the best constant predictor: the held-out actions' mean),
  //   action_r2 (mean over dims), action_r2_<d> per action dim, action_steps   (any action path;
  //   the grounded one when both ran: EX's inverse dynamics)
  //   future_mse, future_copy_mse (predicting "the next frame looks like this one"),
  //   future_steps                                                              (planner stages)
  std::map<std::string, double> diagnostics;
  std::string checkpoint;       // checkpoints/iter_NNN (or latest when iterations are not kept)
  std::optional<double> score;  // from the callback (e.g. evaluation success rate)
};

struct TrainResult {
  std::vector<IterationReport> iterations;
  int best_iteration = 0;
  std::string best_checkpoint, latest_checkpoint;
  double steps_per_s = 0;  // optimiser steps per second over this process's steps
  int world_size = 1;
  double allreduce_s = 0;       // seconds in gradient and loss all-reduces (several processes)
  int64_t allreduce_bytes = 0;  // bytes all-reduced by this process over its steps
};

struct TrainerOptions {
  bool resume = false;            // continue from <run>/checkpoints/latest if it exists
  bool overwrite = false;         // a non-empty run directory is cleared first (else it needs resume)
  bool progress = true;           // progress lines on stdout
  int64_t stop_after_steps = -1;  // stop (as if interrupted) after this many steps in total; -1: never
  std::string command;            // recorded in run.json
  // Called after each iteration's checkpoint with the policy in eval mode; a returned value
  // is the iteration's score and "best" then means the highest score (the paper picks the
  // best finetuning iteration by success rate).
  using IterationCallback = std::function<std::optional<double>(const IterationReport&, const models::Policy&)>;
  IterationCallback on_iteration;
  // The data-parallel group this process belongs to (distributed::JoinFromEnvironment);
  // nullptr: one process. The callback above then runs on every rank; rank 0's score counts.
  std::shared_ptr<distributed::Group> group;
};

class Trainer {
 public:
  Trainer(RunConfig config, std::string run_dir, TrainerOptions options = {});
  ~Trainer();

  TrainResult Run();

  models::PolicyImpl& policy();

 private:
  struct State;
  std::unique_ptr<State> s_;
};

// Content hash (FNV-1a 64, hex) of a file: recorded in run.json so results can be tied to
// the exact data.
std::string FileHash(const std::string& path);

}  // namespace plex::training
