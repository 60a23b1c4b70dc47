// plex import-reference STATE_DICT.pt --config MODEL.yaml --out CHECKPOINT_DIR
// plex export-reference CHECKPOINT_DIR --out state_dict.pt [--strict]
// Checkpoints of the authors' Python implementation in and out (plex/export/reference_checkpoint.h).
#include <cstdio>
#include <filesystem>
#include <memory>

#include "plex/cli/commands.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/export/reference_checkpoint.h"
#include "plex/models/config.h"
#include "plex/models/reference_interop.h"
#include "plex/models/torch_save.h"

namespace fs = std::filesystem;

namespace plex::cli {
namespace {

struct ImportOptions {
  std::string state_dict, config, out;
  std::vector<std::string> sets;
  bool overwrite = false;
};

struct ExportOptions {
  std::string checkpoint, out;
  bool strict = false;
};

// An output must not destroy an input or a directory of the user's.
// import-reference writes a checkpoint directory: never the input, never a user's other directory
void CheckOutputDirectory(const std::string& out, const std::string& input) {
  std::error_code ec;
  if (fs::exists(input, ec) && fs::exists(out, ec) && fs::equivalent(out, input, ec))
    throw UserError(out + ": is the input itself; choose another --out");
  if (!fs::exists(out, ec)) return;
  if (fs::is_directory(out, ec) && !fs::exists(fs::path(out) / "model.pt", ec) && !fs::is_empty(out, ec))
    throw UserError(out + ": exists and is not a checkpoint directory; refusing to replace it");
}

// `--set key=value` on a model config, through the same strict reader as a file.
models::ModelConfig WithOverrides(const models::ModelConfig& c, const std::vector<std::string>& sets,
                                  const std::string& origin) {
  if (sets.empty()) return c;
  YAML::Node root = YAML::Load(ToYaml(c));
  for (const auto& spec : sets) ApplyYamlOverride(root, spec);
  models::ModelConfig out;
  LoadYamlString(YAML::Dump(root), origin + " with --set", &out);
  CheckConfig(out, origin + " with --set", "");  // keys as the --set spelled them, no `model.` prefix
  return out;
}

int Import(const ImportOptions& o) {
  models::ModelConfig config;
  const models::TensorDictFile file = models::ReadTensorDictFile(o.state_dict);  // read once
  if (!o.config.empty()) {
    config = WithOverrides(models::LoadModelConfig(o.config), o.sets, o.config);
  } else {
    std::vector<std::string> notes;
    config = models::DeriveReferenceConfig(models::ResolveReferenceAliases(file.tensors, o.state_dict), file.order,
                                           models::ModelConfig{}, o.state_dict, &notes);
    std::printf("model config derived from %s (saved as %s/config.yaml; --set key=value changes a setting):\n",
                o.state_dict.c_str(), o.out.c_str());
    for (const auto& n : notes) std::printf("  %s\n", n.c_str());
    for (const auto& set : o.sets) std::printf("  --set %s\n", set.c_str());
    config = WithOverrides(config, o.sets, o.state_dict + " (derived config)");
    config.Validate(o.state_dict + " (derived config)");
  }
  CheckOutputDirectory(o.out, o.state_dict);
  std::error_code ec;
  if (fs::exists(o.out, ec) && !o.overwrite) throw UserError(o.out + ": exists; pass --overwrite to replace it");
  const auto r = exporting::ImportReferenceCheckpoint(file, o.state_dict, config, o.out);
  std::printf(
      "imported %s (%s format, %zu entries: %zu mapped, %zu aliases checked equal, %zu reference-only kept "
      "in %s) into %s: %lld parameter values, model %s\n",
      o.state_dict.c_str(), r.format.c_str(), r.file_keys, r.mapped, r.aliases, r.kept, exporting::kReferenceExtraFile,
      o.out.c_str(), static_cast<long long>(r.parameters), config.kind.c_str());
  return 0;
}

int Export(const ExportOptions& o) {
  CheckOutputFile(o.out, {o.checkpoint}, "--out");
  const auto r = exporting::ExportReferenceStateDict(o.checkpoint, o.out, o.strict);
  std::printf(
      "wrote %s: %zu entries (%zu aliases, %zu reference-only kept from the import, %zu made for --strict); "
      "load with model.load_state_dict(torch.load(path)%s)\n",
      o.out.c_str(), r.keys, r.aliases, r.kept, r.synthesized, (o.strict || r.kept > 0) ? "" : ", strict=False");
  return 0;
}

}  // namespace

void AddReferenceCommands(CLI::App& app, std::vector<Command>* out) {
  auto im = std::make_shared<ImportOptions>();
  auto* imp = app.add_subcommand("import-reference",
                                 "a state_dict saved by the authors' Python code as a plex checkpoint directory");
  imp->add_option("state_dict", im->state_dict, "torch.save(model.state_dict()) file (zip or legacy format)")
      ->required();
  imp->add_option("--config", im->config,
                  "model YAML (a `model:` section or a bare model config); without it the config is derived from the "
                  "file's shapes, the rest from --set and the paper's Meta-World defaults");
  imp->add_option("--set", im->sets, "override a model key, e.g. --set 'masked=[action]' (repeatable)");
  imp->add_option("--out", im->out,
                  "checkpoint directory to write (config.yaml, model.pt, meta.json, reference_extra.pt)")
      ->required();
  imp->add_flag("--overwrite", im->overwrite, "replace an existing checkpoint directory at --out");
  out->push_back({imp, [im] { return Import(*im); }});

  auto ex = std::make_shared<ExportOptions>();
  auto* exp = app.add_subcommand("export-reference",
                                 "a plex checkpoint as a state_dict file the authors' load_state_dict accepts");
  exp->add_option("checkpoint", ex->checkpoint, "checkpoint directory")->required();
  exp->add_option("--out", ex->out, "output file, e.g. state_dict.pt")->required();
  exp->add_flag(
      "--strict", ex->strict,
      "also make the reference-only tensors (unused parameters, masks) so load_state_dict(strict=True) accepts it");
  out->push_back({exp, [ex] { return Export(*ex); }});
}

}  // namespace plex::cli
