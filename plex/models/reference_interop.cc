#include "plex/models/reference_interop.h"

#include <cstdio>
#include <fstream>
#include <iterator>
#include <regex>
#include <set>

#include "plex/core/error.h"
#include "plex/models/gpt2.h"
#include "plex/models/image_encoder.h"

namespace plex::models {

bool IsIgnorableReferenceKey(const std::string& key) {
  static const std::regex ignorable(
      R"((^|.*\.)attn\.(bias|masked_bias)$)"           // causal-mask buffers (recomputed)
      R"(|.*position_encoder\.inv_freq$)"              // sinusoid frequencies (recomputed)
      R"(|^context_encoder\..*)"                       // alias of image_encoder / state_encoder
      R"(|.*\.wte\.weight$)"                           // unused GPT-2 token table
      R"(|^predict_(proprio|return)\..*)"              // heads the reference never trains
      R"(|^embed_inv_d_ln\..*)"                        // executor input LN, never applied
      R"(|^missing_(context|state|image)_embedding$)"  // placeholders never used
      R"(|.*num_batches_tracked$)");
  return std::regex_match(key, ignorable);
}

void ImportReference(torch::nn::Module& module, const std::vector<ReferenceName>& names,
                     const TensorMap& reference, const std::string& origin) {
  auto params = module.named_parameters(/*recurse=*/true);
  auto buffers = module.named_buffers(/*recurse=*/true);
  std::set<std::string> used;
  torch::NoGradGuard no_grad;
  for (const auto& n : names) {
    auto it = reference.find(n.reference);
    if (n.ours.empty()) {  // known and unused here: accept it when present
      used.insert(n.reference);
      continue;
    }
    if (it == reference.end())
      throw UserError(origin + ": reference key '" + n.reference + "' (for " + n.ours + ") is missing");
    torch::Tensor* dst = params.find(n.ours);
    if (!dst) dst = buffers.find(n.ours);
    TORCH_INTERNAL_ASSERT(dst, "mapping names unknown parameter ", n.ours);
    torch::Tensor src = n.transpose ? it->second.t() : it->second;
    if (src.sizes() != dst->sizes()) {
      std::ostringstream m;
      m << origin << ": reference key '" << n.reference << "' has shape " << it->second.sizes()
        << ", expected " << (n.transpose ? dst->t().sizes() : dst->sizes()) << " for " << n.ours;
      throw UserError(m.str());
    }
    dst->copy_(src);
    used.insert(n.reference);
  }
  for (const auto& [key, value] : reference)
    if (!used.count(key) && !IsIgnorableReferenceKey(key))
      throw UserError(origin + ": reference key '" + key + "' has no counterpart in this model "
                      "(check the model config: position encoding, dims, cameras)");
}

TensorMap ExportReference(const torch::nn::Module& module, const std::vector<ReferenceName>& names) {
  auto params = module.named_parameters(true);
  auto buffers = module.named_buffers(true);
  TensorMap out;
  for (const auto& n : names) {
    if (n.ours.empty()) continue;
    const torch::Tensor* src = params.find(n.ours);
    if (!src) src = buffers.find(n.ours);
    TORCH_INTERNAL_ASSERT(src, "mapping names unknown parameter ", n.ours);
    out[n.reference] = (n.transpose ? src->t() : *src).detach().contiguous().clone();
  }
  return out;
}

void AppendBlockNames(const BlockImpl& block, const std::string& o, const std::string& r,
                      std::vector<ReferenceName>* out) {
  auto add = [&](const std::string& ours, const std::string& ref, bool t = false) {
    out->push_back({o + ours, r + ref, t});
  };
  for (const char* ln : {"ln_1", "ln_2"}) {
    add(std::string(ln) + ".weight", std::string(ln) + ".weight");
    add(std::string(ln) + ".bias", std::string(ln) + ".bias");
  }
  add("attn.qkv.weight", "attn.c_attn.weight", true);
  add("attn.qkv.bias", "attn.c_attn.bias");
  add("attn.proj.weight", "attn.c_proj.weight", true);
  add("attn.proj.bias", "attn.c_proj.bias");
  if (block.attn->r_net) {
    add("attn.r_net.weight", "attn.r_net.weight");
    add("attn.r_w_bias", "attn.r_w_bias");
    add("attn.r_r_bias", "attn.r_r_bias");
  }
  add("mlp_fc.weight", "mlp.c_fc.weight", true);
  add("mlp_fc.bias", "mlp.c_fc.bias");
  add("mlp_proj.weight", "mlp.c_proj.weight", true);
  add("mlp_proj.bias", "mlp.c_proj.bias");
}

void AppendGPT2Names(const GPT2Impl& gpt, const std::string& o, const std::string& r,
                     std::vector<ReferenceName>* out) {
  for (size_t l = 0; l < gpt.blocks->size(); ++l) {
    const std::string idx = std::to_string(l);
    AppendBlockNames(*gpt.blocks->ptr(l)->as<BlockImpl>(), o + "blocks." + idx + ".", r + "h." + idx + ".", out);
  }
  out->push_back({o + "ln_f.weight", r + "ln_f.weight"});
  out->push_back({o + "ln_f.bias", r + "ln_f.bias"});
}

namespace {
// our camera-encoder name -> robomimic VisualCore name (nets.0 = backbone, whose torchvision
// children are conv1=0, bn1=1, relu=2, maxpool=3, layer1..4=4..7; nets.1 = SpatialSoftmax;
// nets.2 = Flatten; nets.3 = Linear)
std::string RobomimicCameraName(const std::string& ours) {
  static const std::vector<std::pair<std::string, std::string>> rules = {
      {"trunk.conv1.", "nets.0.nets.0."}, {"trunk.bn1.", "nets.0.nets.1."},
      {"trunk.layer1.", "nets.0.nets.4."}, {"trunk.layer2.", "nets.0.nets.5."},
      {"trunk.layer3.", "nets.0.nets.6."}, {"trunk.layer4.", "nets.0.nets.7."},
      {"trunk.", "nets.0."},  // light trunk: our own layout under the backbone slot
      {"pool.", "nets.1."},   {"fc.", "nets.3."}};
  for (const auto& [from, to] : rules)
    if (ours.compare(0, from.size(), from) == 0) return to + ours.substr(from.size());
  return "";
}
}  // namespace

void AppendObsEncoderNames(const ObsEncoderImpl& enc, const std::string& o, const std::string& r,
                           std::vector<ReferenceName>* out) {
  if (!enc.cameras) return;  // low-dim: identity has no parameters; the MLP has no reference twin
  for (const auto& cam : enc.config().image.cameras) {
    auto camera = enc.camera(cam);
    auto add = [&](const std::string& name) {
      if (name.size() >= 19 && name.compare(name.size() - 19, 19, "num_batches_tracked") == 0) return;
      const std::string ref = RobomimicCameraName(name);
      if (ref.empty()) return;
      out->push_back({o + "cameras." + cam + "." + name, r + "obs_nets." + cam + "_image." + ref});
    };
    for (const auto& p : camera->named_parameters(true)) add(p.key());
    for (const auto& b : camera->named_buffers(true)) add(b.key());
  }
}

void ImportReferenceBlock(BlockImpl& block, const TensorMap& reference, const std::string& ref_prefix) {
  std::vector<ReferenceName> names;
  AppendBlockNames(block, "", ref_prefix, &names);
  TensorMap subset;  // the file also holds the transformer-level inv_freq
  for (const auto& n : names) {
    auto it = reference.find(n.reference);
    if (it != reference.end()) subset[n.reference] = it->second;
  }
  ImportReference(block, names, subset, "reference block");
}

TensorMap LoadTensorDict(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw UserError(path + ": cannot open");
  std::vector<char> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  c10::IValue iv;
  try {
    iv = torch::pickle_load(bytes);
  } catch (const c10::Error& e) {
    throw UserError(path + ": not a torch.save() file: " + e.what_without_backtrace());
  }
  if (!iv.isGenericDict()) throw UserError(path + ": expected a dict[str, Tensor]");
  TensorMap out;
  for (const auto& kv : iv.toGenericDict()) {
    if (!kv.key().isString() || !kv.value().isTensor())
      throw UserError(path + ": expected a dict[str, Tensor], found another entry type");
    out[kv.key().toStringRef()] = kv.value().toTensor();
  }
  return out;
}

void SaveTensorDict(const TensorMap& tensors, const std::string& path) {
  c10::Dict<std::string, torch::Tensor> dict;
  for (const auto& [k, v] : tensors) dict.insert(k, v.cpu().contiguous());
  std::vector<char> bytes = torch::pickle_save(c10::IValue(dict));
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    if (!f) throw UserError(tmp + ": cannot open for writing");
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!f) throw UserError(tmp + ": write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw UserError(path + ": rename from " + tmp + " failed");
}

}  // namespace plex::models
