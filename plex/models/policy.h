// The interface every model of the registry implements (PLEX, Decision Transformer,
// MLP-BC), so trainers, evaluators, the summary and the exporter treat them alike.
#pragma once

#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

#include "plex/models/batch.h"
#include "plex/models/config.h"
#include "plex/models/reference_interop.h"

namespace plex::models {

// Per-stage loss weights (PLEX: EX pretraining 1/0/0, PL pretraining 0/0/1, finetuning
// 0/1/1, BC 0/1/1 with everything trainable). Baselines use `action` only.
struct LossWeights {
  double grounded = 1.0;   // executor action loss with the true next-frame embedding
  double predicted = 1.0;  // executor action loss with the planner's prediction
  double future = 1.0;     // planner embedding-prediction loss (stop-gradient pass)
  double action = 1.0;     // baselines' action loss

  // The weight of a loss term by its name in PolicyOutput::losses (grounded | predicted |
  // future | action); UserError for another name.
  double Of(const std::string& term) const;
};

// The loss terms a model may report, in the order data-parallel training reduces them.
inline const std::vector<std::string>& LossTermNames() {
  static const std::vector<std::string> names{"action", "future", "grounded", "predicted"};
  return names;
}

// The paper's stages: "ex" 1/0/0 (executor + encoders on visuomotor data), "pl" 0/0/1
// (planner on video-only data), "ft" 0/1/1 (finetuning on target-task demos), "bc" 0/1/1
// (everything from scratch), "all" 1/1/1 (the reference's default sum). `action` is 1 in
// every stage (baselines). Unknown names are a UserError listing the valid ones.
LossWeights StageLossWeights(const std::string& stage);

struct PolicyOutput {
  TensorMap outputs;  // named tensors (actions per path, predicted embeddings, ...)
  TensorMap losses;   // named scalar losses, weighted sum under "total"
  // Per term of `losses` ("total" aside): how many positions its masked mean divided by (a
  // scalar tensor). Data-parallel training weighs each rank's terms by these so that N
  // processes follow the one-process batch mean exactly (plex/training/trainer.cc); a term
  // without a count is averaged over ranks instead.
  TensorMap loss_counts;
};

// One row of the parameter report (plex model-summary, freezing).
struct ComponentCount {
  std::string name;       // top-level component, e.g. "planner"
  int64_t total = 0;      // parameters
  int64_t trainable = 0;  // with requires_grad
};

// A row of `plex model-summary`: the parameters under `prefix` (a name or a dotted prefix),
// and what the authors' implementation holds for the same component. Rows with an empty
// prefix are reference-only parameters this implementation does not create.
struct ComponentSpec {
  std::string prefix;           // ours, e.g. "planner.gpt"; empty = reference only
  std::string reference;        // the reference's name for it ("" = none)
  int64_t reference_extra = 0;  // parameters the reference holds there beyond ours
  std::string note;             // why they differ
};

class PolicyImpl : public torch::nn::Module {
 public:
  explicit PolicyImpl(ModelConfig config) : config_(std::move(config)) {}
  ~PolicyImpl() override = default;

  // Training/validation forward on a window batch; computes only the loss terms whose
  // weight is non-zero.
  virtual PolicyOutput Forward(const Batch& batch, const LossWeights& weights) = 0;

  // Deployment: `window` holds the last T <= K steps of each episode (left padded by the
  // caller or not at all); returns the action for the last step [B, a].
  virtual torch::Tensor Act(const Batch& window) = 0;

  // Sets requires_grad per the tune styles (see plex/models/freezing.h).
  virtual void ApplyTune(const TuneConfig& tune) = 0;

  // Our parameter names -> the authors' state_dict keys (see reference_interop.h).
  virtual std::vector<ReferenceName> ReferenceNames() const = 0;

  // Summary layout; the default is one row per top-level component with no reference.
  virtual std::vector<ComponentSpec> Components() const;

  const ModelConfig& config() const { return config_; }

 protected:
  ModelConfig config_;
};

using Policy = std::shared_ptr<PolicyImpl>;

}  // namespace plex::models
