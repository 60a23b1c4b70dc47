// Building blocks the experiment protocols share (generalization.h, ablation.h): a training
// stage that is skipped when finished and resumed when interrupted, and a training run
// evaluated in closed loop after every N iterations whose best iteration is the result (the
// paper's finetuning protocol). No torch in this header.
//
// A run directory holds the trainer's files (plex/training/trainer.h) and, once finished,
// done.json: {"checkpoint": best, "latest", "best_iteration", "steps_per_s", "scores": per iteration
// (null where not evaluated)}. A finished run is reused only when its config.yaml equals the
// config asked for now; otherwise it is a UserError (an experiment never mixes results made
// with different settings in one directory).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "datasets/io/gen_data.h"
#include "datasets/sampling/config.h"
#include "plex/core/config.h"
#include "plex/eval/evaluator.h"
#include "plex/experiment/results.h"
#include "plex/models/config.h"
#include "plex/training/config.h"

namespace plex::distributed {
class Group;
}

namespace plex::experiment {

// Several processes (an experiment program launched by torchrun, srun or `--nproc N`): every
// rank runs the whole protocol in step. Data generation splits the tasks, training splits the
// batches, evaluation splits the episodes; rank 0 alone writes records, tables and figures,
// and the ranks meet at a barrier wherever one reads what rank 0 wrote (docs/distributed.md).
// nullptr (the default): one process.
void UseGroup(std::shared_ptr<distributed::Group> group);
const std::shared_ptr<distributed::Group>& ExperimentGroup();
bool Lead();  // rank 0, or the only process: the one that writes
void Sync();  // a barrier across the ranks (nothing with one process)

// a / b as a path string.
std::string JoinPath(const std::string& a, const std::string& b);

// A progress line "[experiment] ..." on stdout, flushed (rank 0's only).
void Say(const std::string& line);

// One training run: `seed` seeds the model init, the batches and the dropout stream.
struct StageSpec {
  models::ModelConfig model;
  datasets::SamplerConfig sampler;  // the windows; `datasets` replaced by `datasets` below
  std::vector<datasets::DatasetConfig> datasets;
  training::TrainConfig train;
  uint64_t seed = 0;
  std::string dir;        // the run directory
  std::string cache_dir;  // embedding cache (shared by the runs of a seed)
  // which checkpoint RunStage hands on: latest (the authors' hand-off from stage to stage) |
  // best (lowest validation loss)
  std::string handoff = "best";
};

// Trains (or resumes, or skips when done) `spec`; returns the checkpoint `spec.handoff` names.
std::string RunStage(const StageSpec& spec);

// Trains `spec` evaluating the policy with `eval` after every `eval_every` iterations (and
// after the last one); the best evaluated iteration is the run's success. Each evaluation
// writes <dir>/eval_iter_NNN.csv (videos into eval_iter_NNN_videos when eval.video_episodes
// is set). The row's detail lists the success of every evaluated iteration.
ResultRow TrainEvaluated(const StageSpec& spec, const eval::EvalConfig& eval, int eval_every, const std::string& task,
                         const std::string& condition);

// One line on a finished run's diagnostics.json (training/trainer.h): held-out action MSE
// against the best constant and R^2 per action dim, future-embedding MSE against copying the
// current embedding.
std::string DiagnosticsLine(const std::string& run_dir);

// datasets::GenerateData with progress lines: `what` first, then how many files were written
// and how many were complete already (skipped).
void GenerateDataLogged(const datasets::GenDataOptions& options, const std::string& what);

// Reads an experiment YAML strictly into a default-constructed C (its presets kept where the
// file is silent), `key.path=value` overrides applied first, and validates it.
template <class C>
C LoadExperimentConfig(const std::string& file, const std::vector<std::string>& overrides) {
  YAML::Node root = LoadYamlNode(file);
  for (const auto& o : overrides) ApplyYamlOverride(root, o);
  C c;
  YamlReader reader(root, file, "");
  c.Serialize(&reader);
  reader.CheckNoUnknownKeys();
  c.Validate(file);
  return c;
}

// The evaluation seed of training seed `seed`: each seed is evaluated on its own episodes.
uint64_t EvalSeed(uint64_t base, uint64_t seed);

}  // namespace plex::experiment
