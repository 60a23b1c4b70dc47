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
#include "plex/models/config.h"
#include "plex/models/torch_save.h"  // LoadTensorDict / SaveTensorDict

namespace plex::models {

class GPT2Impl;
class PlexModelImpl;
class BlockImpl;
class ObsEncoderImpl;

struct ReferenceName {
  std::string ours;        // our parameter/buffer name (named_parameters() style); empty =
                           // a reference key this configuration knowingly leaves unused
  std::string reference;   // the reference state_dict key
  bool transpose = false;  // reference stores the transpose (GPT-2 Conv1D)
};

// Reference keys a loader accepts and skips: buffers we recompute (causal masks, inv_freq)
// and parameters the reference creates but never uses (wte, predict_proprio, ...).
bool IsIgnorableReferenceKey(const std::string& key);

// The reference's state_dicts hold some tensors twice, under two names of one module:
//   context_encoder.X                          = image_encoder.X (PLEX) or state_encoder.X (DT)
//   <enc>.obs_nets.<cam>.backbone.X            = <enc>.obs_nets.<cam>.nets.0.X  (VisualCore)
//   <enc>.obs_nets.<cam>.pool.X                = <enc>.obs_nets.<cam>.nets.1.X
// ResolveReferenceAliases checks every alias equal (dtype, shape and every value) to the key
// it aliases and drops it; an alias that differs is a UserError naming both keys (the file
// was edited, or is not what it claims to be). An alias whose original is absent takes its place.
TensorMap ResolveReferenceAliases(const TensorMap& reference, const std::string& origin);
// The alias entries the reference would hold for these canonical tensors (the inverse).
TensorMap ReferenceAliases(const TensorMap& canonical);

// Copies reference tensors into `module`, after ResolveReferenceAliases. Throws UserError
// naming the key when a mapped reference key is missing or a shape differs; unmapped
// reference keys that are not ignorable are an error too (a silently dropped weight would be
// a silent bug). Returns the reference keys accepted but not copied (ignorable, or known
// and unused by this configuration), so a caller can keep them (plex import-reference).
// `origin` (a file name) is used in messages.
std::vector<std::string> ImportReference(torch::nn::Module& module, const std::vector<ReferenceName>& names,
                                         const TensorMap& reference, const std::string& origin);

// Our parameters under reference names (transposed back where needed), ready for
// torch.save / load_state_dict(strict=False) in Python.
TensorMap ExportReference(const torch::nn::Module& module, const std::vector<ReferenceName>& names);

// The tensors a reference PLEX model holds that have no counterpart in `model`, made as the
// reference's constructor makes them: the parameters it never uses (wte, predict_proprio,
// predict_return, embed_inv_d_ln, missing_{context,state,image}_embedding, and
// return_encoder / proprio_encoder when this config has none) as zeros (LayerNorm weights
// one), the causal masks attn.bias (uint8 lower triangle, 2K+1 positions in the planner, 3K
// in the executor) and attn.masked_bias (-1e4), position_encoder.inv_freq, and BatchNorm's
// num_batches_tracked from our buffers. Aliases are not included (ReferenceAliases).
// The layout was read off two reference state_dicts (K = 5 low-dim, K = 30 paper instance).
TensorMap PlexReferenceOnlyTensors(const PlexModelImpl& model);

// A PLEX model config read off a reference state_dict (aliases resolved; `order` is the
// file's key order, which gives the camera order). From the shapes: hidden size, layers of
// both transformers, the position encoding, heads (relative attention only: r_w_bias is
// [heads, h / heads]), K (from the causal masks), cameras, ResNet-18 trunk, keypoints,
// feature size, low-dim input size, proprio and action sizes, action-head depth. What the
// shapes cannot tell (image and crop size, masked modalities, returns, heads without relative
// attention, dropout) keeps `base`'s value. `notes` gets one line per setting: its value and
// where it came from. UserError for a file that is not a reference PLEX state_dict.
ModelConfig DeriveReferenceConfig(const TensorMap& reference, const std::vector<std::string>& order,
                                  const ModelConfig& base, const std::string& origin, std::vector<std::string>* notes);

// Mapping of one GPT-2 (ours at `ours_prefix`, the reference at `ref_prefix`, prefixes
// end with '.' or are empty).
void AppendGPT2Names(const GPT2Impl& gpt, const std::string& ours_prefix, const std::string& ref_prefix,
                     std::vector<ReferenceName>* out);
void AppendBlockNames(const BlockImpl& block, const std::string& ours_prefix, const std::string& ref_prefix,
                      std::vector<ReferenceName>* out);
// Image encoders in robomimic's VisualCore layout (obs_nets.<camera>_image.nets.{0: trunk,
// 1: spatial softmax, 3: Linear}); the low-dim identity has no parameters.
void AppendObsEncoderNames(const ObsEncoderImpl& enc, const std::string& ours_prefix, const std::string& ref_prefix,
                           std::vector<ReferenceName>* out);
// Convenience for a lone block (used by the relattn_block parity test).
void ImportReferenceBlock(BlockImpl& block, const TensorMap& reference, const std::string& ref_prefix);

}  // namespace plex::models
