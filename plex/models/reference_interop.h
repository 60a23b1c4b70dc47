// Loading and writing state_dicts of the authors' Python implementation (microsoft/PLEX).
// Every model lists how its parameter names map to the reference's (ReferenceNames());
// the functions here apply such a list in either direction. The reference's GPT-2 uses
// Conv1D layers whose weights are stored [in, out]: those entries carry transpose = true.
// The mapping tables are documented in docs/reference-interop.md.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "plex/models/batch.h"

namespace plex::models {

class GPT2Impl;
class BlockImpl;
class ObsEncoderImpl;

struct ReferenceName {
  std::string ours;       // our parameter/buffer name (named_parameters() style); empty =
                          // a reference key this configuration knowingly leaves unused
  std::string reference;  // the reference state_dict key
  bool transpose = false; // reference stores the transpose (GPT-2 Conv1D)
};

// Reference keys a loader accepts and skips: buffers we recompute (causal masks, inv_freq),
// aliases (context_encoder.* duplicates image_encoder.*), and parameters the reference
// creates but never uses (wte, predict_proprio, ...).
bool IsIgnorableReferenceKey(const std::string& key);

// Copies reference tensors into `module`. Throws UserError naming the key when a mapped
// reference key is missing or a shape differs; unmapped reference keys that are not
// ignorable are an error too (a silently dropped weight would be a silent bug).
// `origin` (a file name) is used in messages.
void ImportReference(torch::nn::Module& module, const std::vector<ReferenceName>& names,
                     const TensorMap& reference, const std::string& origin);

// Our parameters under reference names (transposed back where needed), ready for
// torch.save / load_state_dict(strict=False) in Python.
TensorMap ExportReference(const torch::nn::Module& module, const std::vector<ReferenceName>& names);

// Mapping of one GPT-2 (ours at `ours_prefix`, the reference at `ref_prefix`, prefixes
// end with '.' or are empty).
void AppendGPT2Names(const GPT2Impl& gpt, const std::string& ours_prefix,
                     const std::string& ref_prefix, std::vector<ReferenceName>* out);
void AppendBlockNames(const BlockImpl& block, const std::string& ours_prefix,
                      const std::string& ref_prefix, std::vector<ReferenceName>* out);
// Image encoders in robomimic's VisualCore layout (obs_nets.<camera>_image.nets.{0: trunk,
// 1: spatial softmax, 3: Linear}); the low-dim identity has no parameters.
void AppendObsEncoderNames(const ObsEncoderImpl& enc, const std::string& ours_prefix,
                           const std::string& ref_prefix, std::vector<ReferenceName>* out);
// Convenience for a lone block (used by the relattn_block parity test).
void ImportReferenceBlock(BlockImpl& block, const TensorMap& reference, const std::string& ref_prefix);

// Reads / writes a torch.save()'d dict[str, Tensor] (the format of torch.save(state_dict)).
TensorMap LoadTensorDict(const std::string& path);
void SaveTensorDict(const TensorMap& tensors, const std::string& path);  // atomic (tmp + rename)

}  // namespace plex::models
