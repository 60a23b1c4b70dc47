// Parameter freezing ("tune styles"), the way the paper finetunes only the planner's last
// block. Styles:
//   image encoder: all | fc (only each camera's final Linear) | none
//   embeddings:    all | none   (combiners, low-dim encoders, placeholders; for the DT also
//                               its embed_ln and timestep table, which sit before the GPT-2)
//   transformer:   all          everything incl. input LayerNorm and position tables
//                  last_block   last GPT-2 block + final LayerNorm (+ the action head for the
//                               executor / DT)
//                  linear_probe final LayerNorm (+ action head): the body is frozen
//                  none
// Every parameter must be covered by some rule: a new module that no rule names is an
// internal error rather than silently frozen or trained.
#pragma once

#include <torch/torch.h>

#include <set>
#include <string>
#include <vector>

#include "plex/models/policy.h"

namespace plex::models {

class ObsEncoderImpl;

class TuneRules {
 public:
  // all parameters under `prefix` trainable or frozen
  void Group(const std::string& prefix, bool trainable);
  void Encoder(const ObsEncoderImpl& enc, const std::string& prefix, const std::string& style);
  // `extras` (input LN, position tables) train only with style "all"; `heads` train with
  // all / last_block / linear_probe
  void Transformer(const std::string& prefix, const std::string& gpt_prefix, int layers,
                   const std::vector<std::string>& extras, const std::vector<std::string>& heads,
                   const std::string& style);
  // sets requires_grad on every parameter of `m`
  void Apply(torch::nn::Module& m) const;

 private:
  std::vector<std::string> covered_, trainable_;
  std::set<const void*> trainable_tensors_;
};

// Trainable vs total parameters per component (first name segment) and in total.
struct ParamReport {
  std::vector<ComponentCount> rows;
  int64_t total = 0, trainable = 0;
};
ParamReport ReportParameters(const torch::nn::Module& m, int depth = 1);
std::string FormatParamReport(const ParamReport& r);

// The trainable parameters (for the optimiser: AdamW over trainable params only).
std::vector<torch::Tensor> TrainableParameters(const torch::nn::Module& m);

}  // namespace plex::models
