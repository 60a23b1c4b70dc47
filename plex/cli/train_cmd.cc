// `plex train --config RUN.yaml --out DIR [--set key=value ...] [--resume | --overwrite] [--nproc N]`: one
// training stage (EX / PL / FT / BC, or a baseline) through plex::training::Trainer, in one
// process or data-parallel over several (launched by torchrun, srun or --nproc:
// docs/distributed.md).
#include <torch/cuda.h>

#include <cstdio>
#include <memory>

#include "plex/cli/commands.h"
#include "plex/core/error.h"
#include "plex/distributed/group.h"
#include "plex/distributed/launch.h"
#include "plex/models/process.h"
#include "plex/training/trainer.h"

namespace plex::cli {

namespace {

struct TrainArgs {
  std::string config, out;
  std::vector<std::string> sets;
  bool resume = false, overwrite = false, quiet = false;
  int64_t stop_after = -1;
  int nproc = 0;
  std::string command;
};

int RunTrain(const TrainArgs& a) {
  training::RunConfig cfg = training::LoadRunConfig(a.config, a.sets);
  // checked here, not in the config: a GPU config must still load (and validate) on a CPU machine
  if (cfg.train.device.rfind("cuda", 0) == 0 && !torch::cuda::is_available())
    throw UserError(a.config + ": key 'train.device': '" + cfg.train.device +
                    "' asked for, but this LibTorch build has no usable CUDA device (use --set train.device=cpu)");
  // the process's settings are the program's to make, not the trainer's (plex/models/process.h)
  ConfigureProcess(cfg.train.threads);
  training::TrainerOptions opt;
  opt.group = distributed::JoinFromEnvironment(cfg.train.distributed, cfg.train.device);
  opt.resume = a.resume;
  opt.overwrite = a.overwrite;
  opt.progress = !a.quiet;
  opt.stop_after_steps = a.stop_after;
  opt.command = a.command;
  training::TrainResult r;
  try {
    training::Trainer trainer(cfg, a.out, opt);
    r = trainer.Run();
  } catch (const std::exception& e) {
    if (opt.group) opt.group->ReportFailure(DescribeError(e));  // the other ranks name this one and why
    throw;
  }
  if (opt.group && opt.group->rank() != 0) return 0;  // rank 0 reports for the job
  if (r.iterations.empty()) {
    std::printf("no iteration completed (%.2f steps/s)\n", r.steps_per_s);
    return 0;
  }
  const auto& best = r.iterations.at(r.best_iteration - 1);
  std::printf("trained %s: %zu iterations, %.2f steps/s; best iteration %d (valid loss %.4f): %s\n",
              cfg.train.stage.c_str(), r.iterations.size(), r.steps_per_s, r.best_iteration, best.valid_loss,
              r.best_checkpoint.c_str());
  return 0;
}

}  // namespace

void AddTrainCommands(CLI::App& app, std::vector<Command>* out) {
  auto a = std::make_shared<TrainArgs>();
  auto* train = app.add_subcommand("train", "train one stage (ex | pl | ft | bc) from a run YAML (model, data, train)");
  train->add_option("--config", a->config, "run YAML with model: / data: / train: sections")->required();
  train->add_option("--out", a->out, "run directory (config, metrics, checkpoints)")->required();
  train->add_option("--set", a->sets, "override a key, e.g. --set train.lr=1e-4 (repeatable)");
  train->add_flag("--resume", a->resume, "continue from <out>/checkpoints/latest (exactly, on CPU)");
  train
      ->add_flag("--overwrite", a->overwrite, "replace the earlier run in a non-empty <out> (its checkpoints, metrics)")
      ->excludes(train->get_option("--resume"));
  train->add_flag("--quiet", a->quiet, "no progress lines");
  train->add_option("--stop-after", a->stop_after, "stop after this many steps in total (to test --resume)")
      ->check(WholeNumber(1, 9223372036854775807LL));
  train->add_option("--nproc", a->nproc, "run as N local processes, data-parallel (torchrun's variables set for each)")
      ->check(WholeNumber(1, 1024));
  out->push_back({train, [a, train] {
                    if (a->nproc > 1) return distributed::LaunchSelf(a->nproc);
                    a->command = "plex train --config " + a->config + " --out " + a->out;
                    for (const auto& s : a->sets) a->command += " --set " + s;
                    if (a->resume) a->command += " --resume";
                    if (a->overwrite) a->command += " --overwrite";
                    return RunTrain(*a);
                  }});
}

}  // namespace plex::cli
