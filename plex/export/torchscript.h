// TorchScript export of trained policies (`plex export`): a self-contained .pt file that
// Python (`torch.jit.load`) and C++ (`torch::jit::load`) run without this library.
//
// The module is built by hand (parameters, buffers and submodules registered on
// torch::jit::Module objects, methods compiled from TorchScript source with define()), so
// batch size and window length stay dynamic; tracing would bake them in. It reproduces
// PlexModelImpl::Act (or DecisionTransformerImpl::Act), the deployment forward: eval mode (no dropout, BatchNorm on
// running statistics), centre crop, the window kept to its last K steps and left-padded to K with zeros (mask 0),
// planner then executor, the action of the last step.
//
// Signature of the exported module (kind plex):
//
//   forward(images: List[Tensor],  # one per camera, in config order: [B,T,3,S,S] uint8,
//                                   # or floating point with values 0..255
//           goal: List[Tensor],    # one per camera: [B,3,S,S] goal image, same encoding;
//                                   # unused (may be empty) for kind dt
//           proprio: Tensor,       # [B,T,P]; ignored (may be empty) when proprio is masked
//                                   # or proprio_dim = 0
//           mask: Tensor,          # [B,T] 1 = real step, 0 = left padding (float or bool)
//           timesteps: Tensor      # [B,T] int64 episode timesteps; used by the global
//                                   # position encoding only (may be empty otherwise)
//          ) -> Tensor             # [B,a] action for the last step of each window
//
// T may be anything >= 1: windows longer than K keep their last K steps, shorter ones are
// left-padded (as PadWindow does for Act). B is free.
//
// Inside the file, besides code and weights, two extra files:
//   config.yaml  the resolved model config under `model:` (plex::ToYaml, loadable with
//                plex::models::LoadModelConfig)
//   meta.json    format, library version, the signature above, the input/output shapes of
//                this model (cameras, image size, K, P, a) and which inputs it uses
//
// Supported: kind plex with position relative | absolute | global (planner and executor
// independently), trunk light | resnet18, one or several cameras, proprio masked or not,
// action head deterministic | gaussian (its mean, as Act); kind dt (Decision Transformer,
// DecisionTransformerImpl::Act) with the same options. Anything else (kinds mlp_bc and
// bc_rnn, gmm heads, obs.kind lowdim, trunk torchscript, condition_on_returns, unmasked
// actions) is a plex::UserError naming the option.
#pragma once

#include <string>

namespace plex::models {
class PolicyImpl;
struct ModelConfig;
}  // namespace plex::models

namespace plex::exporting {

// Names of the extra files stored inside the export.
inline constexpr const char* kConfigExtra = "config.yaml";
inline constexpr const char* kMetaExtra = "meta.json";

// Throws plex::UserError naming the first option of `config` the exporter does not support.
void CheckExportable(const models::ModelConfig& config);

// The forward signature for `config`, with its shapes filled in (what `plex export` prints
// and meta.json stores).
std::string DescribeSignature(const models::ModelConfig& config);

// Builds the TorchScript module of `model` (weights copied to CPU) and saves it with its
// extra files to `out_path`, atomically. UserError for unsupported configs (CheckExportable).
void ExportTorchScript(const models::PolicyImpl& model, const std::string& out_path);

}  // namespace plex::exporting
