#include "plex/models/reference_interop.h"

#include <algorithm>
#include <regex>
#include <set>
#include <sstream>

#include "plex/core/error.h"
#include "plex/models/gpt2.h"
#include "plex/models/image_encoder.h"
#include "plex/models/plex_model.h"

namespace plex::models {

bool IsIgnorableReferenceKey(const std::string& key) {
  static const std::regex ignorable(R"((^|.*\.)attn\.(bias|masked_bias)$)"  // causal-mask buffers (recomputed)
                                    R"(|.*position_encoder\.inv_freq$)"     // sinusoid frequencies (recomputed)
                                    R"(|.*\.wte\.weight$)"                  // unused GPT-2 token table
                                    R"(|^predict_(proprio|return)\..*)"     // heads the reference never trains
                                    R"(|^embed_inv_d_ln\..*)"               // executor input LN, never applied
                                    R"(|^missing_(context|state|image)_embedding$)"  // placeholders never used
                                    R"(|.*num_batches_tracked$)");
  return std::regex_match(key, ignorable);
}

namespace {

bool IsBatchCounter(const std::string& name) {  // BatchNorm's num_batches_tracked buffer
  static const std::string suffix = "num_batches_tracked";
  return name.size() >= suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The originals an alias may stand for, in order of preference; empty if `key` is no alias.
std::vector<std::string> AliasOriginals(const std::string& key) {
  static const std::regex visual_core(R"(^(.*\.obs_nets\.[^.]+)\.(backbone|pool)\.(.*)$)");
  static const std::string context = "context_encoder.";
  if (key.compare(0, context.size(), context) == 0) {
    const std::string rest = key.substr(context.size());
    return {"image_encoder." + rest, "state_encoder." + rest};
  }
  std::smatch m;
  if (std::regex_match(key, m, visual_core))
    return {m[1].str() + (m[2] == "backbone" ? ".nets.0." : ".nets.1.") + m[3].str()};
  return {};
}

bool SameTensor(const torch::Tensor& a, const torch::Tensor& b) {
  return a.scalar_type() == b.scalar_type() && a.sizes() == b.sizes() && torch::equal(a, b);
}

}  // namespace

TensorMap ResolveReferenceAliases(const TensorMap& reference, const std::string& origin) {
  TensorMap out = reference;
  // two passes: context_encoder.…backbone.X -> image_encoder.…backbone.X -> image_encoder.…nets.0.X
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<std::string> aliases;
    for (const auto& [key, value] : out)
      if (!AliasOriginals(key).empty()) aliases.push_back(key);
    for (const auto& alias : aliases) {
      const std::vector<std::string> originals = AliasOriginals(alias);
      const std::string* original = &originals.front();
      for (const auto& o : originals)
        if (out.count(o)) {
          original = &o;
          break;
        }
      auto it = out.find(*original);
      if (it == out.end()) {
        out[*original] = out.at(alias);
      } else if (!SameTensor(it->second, out.at(alias))) {
        const torch::Tensor& a = out.at(alias);
        const torch::Tensor& o = it->second;
        std::ostringstream m;
        m << origin << ": '" << alias << "' is an alias of '" << *original
          << "' (one module saved twice) but differs from it: ";
        if (a.scalar_type() != o.scalar_type() || a.sizes() != o.sizes())
          m << a.scalar_type() << " " << a.sizes() << " vs " << o.scalar_type() << " " << o.sizes();
        else
          m << torch::ne(a, o).sum().item<int64_t>() << " of " << a.numel() << " values differ";
        throw UserError(m.str());
      }
      out.erase(alias);
    }
  }
  return out;
}

TensorMap ReferenceAliases(const TensorMap& canonical) {
  static const std::regex visual_core(R"(^(.*\.obs_nets\.[^.]+)\.nets\.([01])\.(.*)$)");
  TensorMap out;
  auto add_visual_core = [&](const std::string& key, const torch::Tensor& t) {
    std::smatch m;
    if (std::regex_match(key, m, visual_core))
      out[m[1].str() + (m[2] == "0" ? ".backbone." : ".pool.") + m[3].str()] = t;
  };
  for (const auto& [key, t] : canonical) {
    add_visual_core(key, t);
    for (const char* encoder : {"image_encoder.", "state_encoder."}) {
      const std::string prefix = encoder;
      if (key.compare(0, prefix.size(), prefix) != 0) continue;
      const std::string alias = "context_encoder." + key.substr(prefix.size());
      out[alias] = t;
      add_visual_core(alias, t);
    }
  }
  return out;
}

std::vector<std::string> ImportReference(torch::nn::Module& module, const std::vector<ReferenceName>& names,
                                         const TensorMap& with_aliases, const std::string& origin) {
  const TensorMap reference = ResolveReferenceAliases(with_aliases, origin);
  auto params = module.named_parameters(/*recurse=*/true);
  auto buffers = module.named_buffers(/*recurse=*/true);
  std::set<std::string> used;
  torch::NoGradGuard no_grad;
  for (const auto& n : names) {
    auto it = reference.find(n.reference);
    if (n.ours.empty()) continue;  // known and unused here: accepted when present
    if (it == reference.end())
      throw UserError(origin + ": reference key '" + n.reference + "' (for " + n.ours + ") is missing");
    torch::Tensor* dst = params.find(n.ours);
    if (!dst) dst = buffers.find(n.ours);
    TORCH_INTERNAL_ASSERT(dst, "mapping names unknown parameter ", n.ours);
    torch::Tensor src = n.transpose ? it->second.t() : it->second;
    if (src.sizes() != dst->sizes()) {
      std::ostringstream m;
      m << origin << ": reference key '" << n.reference << "' has shape " << it->second.sizes() << ", expected "
        << (n.transpose ? dst->t().sizes() : dst->sizes()) << " for " << n.ours;
      throw UserError(m.str());
    }
    dst->copy_(src);
    used.insert(n.reference);
  }
  std::set<std::string> known_unused;
  for (const auto& n : names)
    if (n.ours.empty()) known_unused.insert(n.reference);
  std::vector<std::string> unused;
  for (const auto& [key, value] : reference) {
    if (used.count(key)) continue;
    if (!known_unused.count(key) && !IsIgnorableReferenceKey(key))
      throw UserError(origin + ": reference key '" + key +
                      "' has no counterpart in this model "
                      "(check the model config: position encoding, dims, cameras)");
    unused.push_back(key);
  }
  return unused;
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

void AppendGPT2Names(const GPT2Impl& gpt, const std::string& o, const std::string& r, std::vector<ReferenceName>* out) {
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
      {"trunk.conv1.", "nets.0.nets.0."},
      {"trunk.bn1.", "nets.0.nets.1."},
      {"trunk.layer1.", "nets.0.nets.4."},
      {"trunk.layer2.", "nets.0.nets.5."},
      {"trunk.layer3.", "nets.0.nets.6."},
      {"trunk.layer4.", "nets.0.nets.7."},
      {"trunk.", "nets.0."},  // light trunk: our own layout under the backbone slot
      {"pool.", "nets.1."},
      {"fc.", "nets.3."}};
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
      if (IsBatchCounter(name)) return;
      const std::string ref = RobomimicCameraName(name);
      if (ref.empty()) return;
      out->push_back({o + "cameras." + cam + "." + name, r + "obs_nets." + cam + "_image." + ref});
    };
    for (const auto& p : camera->named_parameters(true)) add(p.key());
    for (const auto& b : camera->named_buffers(true)) add(b.key());
  }
}

TensorMap PlexReferenceOnlyTensors(const PlexModelImpl& model) {
  const ModelConfig& c = model.config();
  const int64_t h = c.hidden, p = c.proprio_dim;
  TensorMap out;
  auto zeros = [&](const std::string& key, std::vector<int64_t> shape) { out[key] = torch::zeros(shape); };
  for (const char* m : {"context", "state", "image"}) zeros(std::string("missing_") + m + "_embedding", {h});
  zeros("predict_proprio.weight", {p, h});
  zeros("predict_proprio.bias", {p});
  zeros("predict_return.weight", {1, h});
  zeros("predict_return.bias", {1});
  out["embed_inv_d_ln.weight"] = torch::ones({h});
  zeros("embed_inv_d_ln.bias", {h});
  if (!model.return_encoder) {
    zeros("return_encoder.weight", {h, 1});
    zeros("return_encoder.bias", {h});
  }
  if (!model.proprio_encoder) {
    zeros("proprio_encoder.weight", {h, p});
    zeros("proprio_encoder.bias", {h});
  }
  auto transformer = [&](const std::string& ref, const TransformerConfig& t, int64_t positions) {
    zeros(ref + ".wte.weight", {1, h});
    const torch::Tensor mask =
        torch::tril(torch::ones({positions, positions}, torch::kUInt8)).view({1, 1, positions, positions});
    for (int l = 0; l < t.layers; ++l) {
      const std::string block = ref + ".h." + std::to_string(l) + ".attn.";
      out[block + "bias"] = mask.clone();
      out[block + "masked_bias"] = torch::tensor(-1e4);
    }
    if (t.position == "relative")  // omega_k = 1 / 10000^(2k/h), on the transformer
      out[ref + ".position_encoder.inv_freq"] =
          1.0 / torch::pow(10000.0, torch::arange(0, h, 2, torch::kFloat32) / static_cast<double>(h));
  };
  transformer("obs_transformer", c.planner, 2 * static_cast<int64_t>(c.planner.context) + 1);
  transformer("inv_d_transformer", c.executor, 3 * static_cast<int64_t>(c.executor.context));
  if (model.obs_encoder->cameras) {
    for (const auto& cam : c.obs.image.cameras)
      for (const auto& b : model.obs_encoder->camera(cam)->named_buffers(true)) {
        const std::string& name = b.key();
        if (!IsBatchCounter(name)) continue;
        const std::string ref = RobomimicCameraName(name);
        if (!ref.empty()) out["image_encoder.obs_nets." + cam + "_image." + ref] = b.value().clone();
      }
  }
  return out;
}

ModelConfig DeriveReferenceConfig(const TensorMap& ref, const std::vector<std::string>& order, const ModelConfig& base,
                                  const std::string& origin, std::vector<std::string>* notes) {
  auto shape = [&](const std::string& key) -> std::vector<int64_t> {
    auto it = ref.find(key);
    if (it == ref.end()) return {};
    return it->second.sizes().vec();
  };
  auto need = [&](const std::string& key, size_t dims) {
    std::vector<int64_t> s = shape(key);
    if (s.size() != dims)
      throw UserError(
          origin + ": cannot derive the model config: '" + key + "' " +
          (s.empty() ? "is missing" : "has " + std::to_string(s.size()) + " dims, expected " + std::to_string(dims)) +
          " (not a state_dict of the authors' PLEX; pass --config)");
    return s;
  };
  auto note = [&](const std::string& setting, const std::string& from) {
    notes->push_back(setting + "  (" + from + ")");
  };
  ModelConfig c = base;
  c.kind = "plex";
  c.hidden = static_cast<int>(need("embed_obs_tr_ln.weight", 1)[0]);
  note("hidden: " + std::to_string(c.hidden), "embed_obs_tr_ln.weight");

  auto transformer = [&](const std::string& name, const std::string& table, int positions_per_step, int extra,
                         TransformerConfig* t) {
    int layers = 0;
    while (ref.count(name + ".h." + std::to_string(layers) + ".ln_1.weight")) ++layers;
    if (layers == 0) need(name + ".h.0.ln_1.weight", 1);
    t->layers = layers;
    const std::string mask = name + ".h.0.attn.bias";
    const std::vector<int64_t> m = shape(mask);
    if (m.size() == 4 && (m[3] - extra) > 0 && (m[3] - extra) % positions_per_step == 0) {
      t->context = static_cast<int>((m[3] - extra) / positions_per_step);
      note(name + ": context (K) " + std::to_string(t->context), mask + " " + std::to_string(m[3]) + " positions");
    } else {
      note(name + ": context (K) " + std::to_string(t->context), "no causal mask in the file: kept");
    }
    const std::vector<int64_t> r = shape(name + ".h.0.attn.r_w_bias");
    const std::vector<int64_t> tab = shape(table + ".weight");
    if (!r.empty()) {
      t->position = "relative";
      t->heads = static_cast<int>(r.at(0));
      note(name + ": position relative, heads " + std::to_string(t->heads),
           name + ".h.0.attn.r_w_bias [heads, h/heads]");
    } else {
      if (tab.size() != 2)
        throw UserError(origin + ": cannot derive " + name + "'s position encoding: neither r_w_bias nor " + table +
                        " is in the file");
      t->position = tab[0] == t->context ? "absolute" : "global";
      if (t->position == "global") t->max_timestep = static_cast<int>(tab[0]);
      note(name + ": position " + t->position +
               (t->position == "global" ? " (max_timestep " + std::to_string(tab[0]) + ")" : ""),
           table + " rows vs K");
      note(name + ": heads " + std::to_string(t->heads), "not in the shapes without relative attention: kept");
    }
    note(name + ": layers " + std::to_string(layers), name + ".h.N");
  };
  transformer("obs_transformer", "embed_obs_tr_timestep", 2, 1, &c.planner);       // goal + 2 tokens per step
  transformer("inv_d_transformer", "embed_inv_d_tr_timestep", 3, 0, &c.executor);  // 3 tokens per step

  // cameras in the file's order (the reference's obs_nets order = its feature order)
  static const std::regex camera_key(R"(^image_encoder\.obs_nets\.(.+)_image\.nets\.3\.weight$)");
  std::vector<std::string> cameras;
  for (const auto& key : order) {
    std::smatch mt;
    static const std::string context = "context_encoder.";
    const std::string canonical =
        key.compare(0, context.size(), context) == 0 ? "image_encoder." + key.substr(context.size()) : key;
    if (std::regex_match(canonical, mt, camera_key) &&
        std::find(cameras.begin(), cameras.end(), mt[1].str()) == cameras.end())
      cameras.push_back(mt[1].str());
  }
  if (cameras.empty()) {
    c.obs.kind = "lowdim";
    c.obs.lowdim_encoder = "identity";
    c.obs.lowdim_dim = static_cast<int>(need("image_obs_combiner.weight", 2)[1]);
    note("obs: lowdim, lowdim_dim " + std::to_string(c.obs.lowdim_dim),
         "no obs_nets; image_obs_combiner.weight [h, F]");
  } else {
    c.obs.kind = "image";
    c.obs.image.cameras = cameras;
    std::string list;
    for (const auto& cam : cameras) list += (list.empty() ? "" : ", ") + cam;
    note("obs: image, cameras [" + list + "]", "image_encoder.obs_nets.<camera>_image, in file order");
    const std::string base_key = "image_encoder.obs_nets." + cameras.front() + "_image.";
    if (!ref.count(base_key + "nets.0.nets.4.0.conv1.weight"))
      throw UserError(origin + ": cannot derive the trunk: '" + base_key +
                      "nets.0' is not a ResNet-18 layout; pass --config");
    c.obs.image.trunk = "resnet18";
    c.obs.image.keypoints = static_cast<int>(need(base_key + "nets.1.nets.weight", 4)[0]);
    c.obs.image.feature_dim = static_cast<int>(need(base_key + "nets.3.weight", 2)[0]);
    note("obs.image: trunk resnet18, keypoints " + std::to_string(c.obs.image.keypoints) + ", feature_dim " +
             std::to_string(c.obs.image.feature_dim),
         "nets.0 layout, nets.1.nets.weight, nets.3.weight");
    note("obs.image: image_size " + std::to_string(c.obs.image.image_size) + ", crop_size " +
             std::to_string(c.obs.image.crop_size),
         "not in the shapes: kept");
  }
  c.proprio_dim = static_cast<int>(need("proprio_encoder.weight", 2)[1]);
  note("proprio_dim: " + std::to_string(c.proprio_dim), "proprio_encoder.weight [h, p]");
  int linears = 0;
  while (ref.count("predict_action." + std::to_string(2 * linears) + ".weight")) ++linears;
  const std::vector<int64_t> out =
      need("predict_action." + std::to_string(2 * std::max(linears - 1, 0)) + ".weight", 2);
  c.action_dim = static_cast<int>(out[0]);
  c.action_head.kind = "deterministic";
  c.action_head.hidden_layers = linears - 1;
  note("action_dim: " + std::to_string(c.action_dim) + ", action_head: deterministic, hidden_layers " +
           std::to_string(c.action_head.hidden_layers),
       "predict_action.N");
  std::string masked;
  for (const auto& m : c.masked) masked += (masked.empty() ? "" : ", ") + m;
  note("masked: [" + masked + "], condition_on_returns: " + (c.condition_on_returns ? "true" : "false"),
       "not in the shapes: kept (the reference creates every encoder whatever it uses)");
  return c;
}

void ImportReferenceBlock(BlockImpl& block, const TensorMap& reference, const std::string& ref_prefix) {
  std::vector<ReferenceName> names;
  AppendBlockNames(block, "", ref_prefix, &names);
  TensorMap subset;  // the file also holds the transformer-level inv_freq
  for (const auto& n : names) {
    auto it = reference.find(n.reference);
    if (it != reference.end()) subset[n.reference] = it->second;
  }
  (void)ImportReference(block, names, subset, "reference block");
}

}  // namespace plex::models
