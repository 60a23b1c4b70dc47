// plex export CHECKPOINT_DIR --out policy.pt: a checkpoint as a self-contained TorchScript
// module (plex/export/torchscript.h, docs/export.md).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "plex/checkpoint/checkpoint.h"
#include "plex/cli/commands.h"
#include "plex/core/files.h"
#include "plex/export/torchscript.h"

namespace plex::cli {
namespace {

struct ExportOptions {
  std::string checkpoint;
  std::string out;
};

int Export(const ExportOptions& o) {
  CheckOutputFile(o.out, {o.checkpoint}, "--out");
  auto policy = plex::checkpoint::LoadPolicy(o.checkpoint);  // eval mode, CPU
  plex::exporting::ExportTorchScript(*policy, o.out);
  const auto bytes = std::filesystem::file_size(o.out);
  std::printf("wrote %s (%.1f MB; model %s from %s; extra files %s, %s)\n", o.out.c_str(), bytes / 1e6,
              policy->config().kind.c_str(), o.checkpoint.c_str(), plex::exporting::kConfigExtra,
              plex::exporting::kMetaExtra);
  std::cout << plex::exporting::DescribeSignature(policy->config());
  return 0;
}

}  // namespace

void AddExportCommands(CLI::App& app, std::vector<Command>* out) {
  auto o = std::make_shared<ExportOptions>();
  auto* cmd = app.add_subcommand("export", "a checkpoint as a TorchScript module (torch.jit.load in Python or C++)");
  cmd->add_option("checkpoint", o->checkpoint, "checkpoint directory (config.yaml, model.pt)")->required();
  cmd->add_option("--out", o->out, "output file, e.g. policy.pt")->required();
  out->push_back({cmd, [o] { return Export(*o); }});
}

}  // namespace plex::cli
