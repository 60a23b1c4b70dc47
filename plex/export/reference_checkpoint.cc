#include "plex/export/reference_checkpoint.h"

#include <cmath>
#include <filesystem>
#include <set>

#include "plex/checkpoint/checkpoint.h"
#include "plex/core/error.h"
#include "plex/models/plex_model.h"
#include "plex/models/reference_interop.h"
#include "plex/models/registry.h"

namespace fs = std::filesystem;

namespace plex::exporting {
namespace {

// Every parameter of ours must have a reference name, or the file would silently lack it on
// export and leave it at its initial value on import (e.g. kind dt with images: the reference
// DT's layout is known only for full-state observations).
std::vector<models::ReferenceName> CoveringNames(const models::PolicyImpl& policy, const std::string& where) {
  const auto names = policy.ReferenceNames();
  if (names.empty())
    throw UserError(where + ": model kind '" + policy.config().kind +
                    "' has no counterpart in the reference implementation");
  std::set<std::string> mapped;
  for (const auto& n : names) mapped.insert(n.ours);
  for (const auto& p : policy.named_parameters())
    if (!mapped.count(p.key()))
      throw UserError(where + ": parameter '" + p.key() + "' of this " + policy.config().kind +
                      " model has no counterpart in the reference's state_dict layout (options the reference "
                      "implementation does not have, e.g. image observations for kind dt)");
  return names;
}

}  // namespace

ReferenceImportReport ImportReferenceCheckpoint(const std::string& state_dict_path, const models::ModelConfig& config,
                                                const std::string& out_dir) {
  return ImportReferenceCheckpoint(models::ReadTensorDictFile(state_dict_path), state_dict_path, config, out_dir);
}

ReferenceImportReport ImportReferenceCheckpoint(const models::TensorDictFile& file, const std::string& state_dict_path,
                                                const models::ModelConfig& config, const std::string& out_dir) {
  models::Policy policy = models::MakePolicy(config);
  const auto names = CoveringNames(*policy, state_dict_path);
  const models::TensorMap resolved = models::ResolveReferenceAliases(file.tensors, state_dict_path);
  const std::vector<std::string> unused = models::ImportReference(*policy, names, resolved, state_dict_path);

  ReferenceImportReport r;
  r.format = file.format;
  r.file_keys = file.tensors.size();
  r.aliases = file.tensors.size() - resolved.size();
  r.kept = unused.size();
  r.mapped = resolved.size() - unused.size();
  std::set<std::string> copied;
  for (const auto& n : names)
    if (!n.ours.empty() && resolved.count(n.reference)) copied.insert(n.ours);
  for (const auto& p : policy->named_parameters())
    if (copied.count(p.key())) r.parameters += p.value().numel();

  models::TensorMap extra;
  for (const auto& key : unused) extra[key] = resolved.at(key);
  checkpoint::CheckpointMeta meta;
  meta.stage = "import";
  meta.valid_loss = std::nan("");
  meta.run_dir = fs::absolute(state_dict_path).string();  // where the weights came from
  policy->eval();
  checkpoint::SavePolicyCheckpoint(*policy, meta, out_dir, [&](const std::string& tmp) {
    models::SaveTensorDict(extra, (fs::path(tmp) / kReferenceExtraFile).string());
  });
  return r;
}

ReferenceExportReport ExportReferenceStateDict(const std::string& checkpoint_dir, const std::string& out, bool strict) {
  models::Policy policy = checkpoint::LoadPolicy(checkpoint_dir);
  const auto names = CoveringNames(*policy, checkpoint_dir);
  models::TensorMap sd = models::ExportReference(*policy, names);
  ReferenceExportReport r;
  const fs::path extra_file = fs::path(checkpoint_dir) / kReferenceExtraFile;
  if (fs::exists(extra_file)) {
    const models::TensorMap extra = models::LoadTensorDict(extra_file.string());
    for (const auto& [key, t] : extra) {
      if (sd.count(key))
        throw UserError(extra_file.string() + ": '" + key + "' is also one of the model's own tensors");
      sd[key] = t;
    }
    r.kept = extra.size();
  }
  if (strict) {
    const auto* plex_model = dynamic_cast<const models::PlexModelImpl*>(policy.get());
    if (!plex_model)
      throw UserError(checkpoint_dir + ": --strict knows the reference-only tensors of kind plex only (this is kind '" +
                      policy->config().kind + "'); load the file with strict=False");
    for (const auto& [key, t] : models::PlexReferenceOnlyTensors(*plex_model))
      if (!sd.count(key)) {
        sd[key] = t;
        ++r.synthesized;
      }
  }
  // last, so that kept and made tensors of the encoders get their aliases too
  const models::TensorMap aliases = models::ReferenceAliases(sd);
  r.aliases = aliases.size();
  sd.insert(aliases.begin(), aliases.end());
  r.keys = sd.size();
  std::vector<std::string> order;  // the mapping's order: cameras in config order, as the reference's obs_nets
  for (const auto& n : names) order.push_back(n.reference);
  models::SaveTensorDict(sd, out, order);
  return r;
}

}  // namespace plex::exporting
