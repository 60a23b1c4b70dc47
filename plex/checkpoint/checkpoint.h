// Checkpoints: one directory per checkpoint, written under a temporary name and renamed into
// place (plex/core/files.h), so an interrupted run keeps the previous one intact.
//
//   <dir>/config.yaml   the resolved ModelConfig (`model:` key): the checkpoint alone rebuilds
//                       the policy, whatever YAML the run started from
//   <dir>/model.pt      every parameter and buffer (torch::serialize archive, our names)
//   <dir>/meta.json     stage, iteration, step, validation loss, library version, and the
//                       size and FNV-1a hash of every other file (checked when it is read)
//   <dir>/optimizer.pt, rng.pt, trainer.json
//                       (training checkpoints only) AdamW state, generator states, step and
//                       history: what `plex train --resume` needs to continue exactly
#pragma once

#include <torch/torch.h>

#include <functional>
#include <string>

#include "plex/core/version.h"
#include "plex/models/policy.h"

namespace plex::checkpoint {

struct CheckpointMeta {
  std::string stage;      // ex | pl | ft | bc (or "" for a bare policy)
  int iteration = 0;      // iterations completed
  int64_t step = 0;       // optimiser steps completed
  double valid_loss = 0;  // validation loss at this checkpoint (NaN if none)
  std::string run_dir;    // the run that wrote it
};

// Writes config.yaml, model.pt and meta.json into `dir` (atomically; replaces an existing one).
// `extra` is called with the temporary directory to add more files (optimizer.pt, ...) before
// meta.json and the rename. An existing directory is replaced only if it is a checkpoint.
void SavePolicyCheckpoint(const models::PolicyImpl& policy, const CheckpointMeta& meta, const std::string& dir,
                          const std::function<void(const std::string& tmp_dir)>& extra = nullptr);

// Checks <dir>/<name> against the size and hash meta.json records: a truncated, corrupt or
// edited file is a UserError naming it. (Checkpoints from before checksums pass unchecked.)
void VerifyCheckpointFile(const std::string& dir, const std::string& name);

// The text of a checkpoint's config.yaml for `config`: the resolved ModelConfig under a
// `model:` key (also what a TorchScript export embeds, so both read back the same way).
std::string ModelConfigFileText(const models::ModelConfig& config);

// The resolved model config of a checkpoint directory (UserError naming the file if absent).
models::ModelConfig LoadCheckpointConfig(const std::string& dir);
CheckpointMeta LoadCheckpointMeta(const std::string& dir);

// Rebuilds the policy from <dir>/config.yaml, loads <dir>/model.pt, moves it to `device` and
// puts it in eval mode. Missing files, or weights that do not match the config, are a
// UserError naming the file and the parameter.
models::Policy LoadPolicy(const std::string& dir, const torch::Device& device = torch::kCPU);

// Copies the weights saved in <dir>/model.pt into `policy` (same architecture required);
// used to start finetuning from a pretrained checkpoint. Parameters missing from the file
// or of another shape are a UserError naming the parameter.
void LoadWeightsInto(models::PolicyImpl& policy, const std::string& dir);

}  // namespace plex::checkpoint
