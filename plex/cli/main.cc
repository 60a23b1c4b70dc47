// The `plex` command-line program. Each subcommand is a thin wrapper over library calls;
// user errors print one line naming the file/key/value and exit with status 2.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>

#include "plex/cli/commands.h"
#include "plex/core/error.h"
#include "plex/core/runtime.h"
#include "plex/models/config.h"
#include "plex/models/freezing.h"
#include "plex/models/registry.h"
#include "plex/models/summary.h"
#include "plex/models/synthetic.h"

namespace {

using plex::models::ModelConfig;

int ModelSummary(const std::string& config_path, bool list) {
  if (list) {
    for (const auto& e : plex::models::ModelRegistry()) std::cout << e.kind << "\t" << e.description << "\n";
    return 0;
  }
  ModelConfig c = plex::models::LoadModelConfig(config_path);
  auto policy = plex::models::MakePolicy(c);
  std::cout << plex::models::FormatSummary(plex::models::Summarize(*policy),
                                           "model " + c.kind + " from " + config_path);
  return 0;
}

int Overfit(const std::string& config_path, const std::string& stage, int steps, int batch, double lr, int threads) {
  torch::set_num_threads(threads);
  plex::SetBlasThreads(threads);
  ModelConfig c = plex::models::LoadModelConfig(config_path);
  auto policy = plex::models::MakePolicy(c);
  auto data = plex::models::SyntheticBatch(c, batch, /*seed=*/c.seed);
  torch::optim::AdamW opt(plex::models::TrainableParameters(*policy),
                          torch::optim::AdamWOptions(lr).weight_decay(1e-5));
  policy->train();
  const auto t0 = std::chrono::steady_clock::now();
  double first = 0, last = 0;
  for (int s = 1; s <= steps; ++s) {
    auto out = policy->Forward(data, plex::models::StageLossWeights(stage));
    opt.zero_grad();
    out.losses.at("total").backward();
    torch::nn::utils::clip_grad_norm_(plex::models::TrainableParameters(*policy), 0.25);
    opt.step();
    last = out.losses.at("total").item<double>();
    if (s == 1) first = last;
    if (s == 1 || s % std::max(1, steps / 10) == 0 || s == steps) {
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double rate = s / el;
      std::printf("step %d/%d  loss %.4f", s, steps, last);
      for (const auto& [k, v] : out.losses)
        if (k != "total") std::printf("  %s %.4f", k.c_str(), v.item<double>());
      std::printf("  %.2f steps/s  ETA %.1f s\n", rate, (steps - s) / rate);
      std::fflush(stdout);
    }
  }
  std::printf("loss %.4f -> %.4f (%.1f%% lower)\n", first, last, 100.0 * (1.0 - last / first));
  if (!(last < first)) {
    std::cerr << "plex overfit: loss did not decrease\n";
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  plex::KeepFreedMemory();  // activations are re-allocated every step (plex/core/runtime.h)
  CLI::App app{"plex: PLEX planner-executor policies (pretrain, finetune, evaluate, export)"};
  app.require_subcommand(1);
  bool debug = false;
  app.add_flag("--debug", debug, "show LibTorch's C++ backtraces in error messages (also PLEX_DEBUG=1)");

  std::string config;
  bool list = false;
  auto* summary = app.add_subcommand("model-summary", "parameter counts per component and in total");
  summary->add_option("--config", config, "model YAML (e.g. experiments/configs/metaworld_paper.yaml)");
  summary->add_flag("--list", list, "list the registered model kinds instead");

  int steps = 200, batch = 4, threads = 1;
  std::string stage = "all";
  double lr = 1e-3;
  auto* overfit = app.add_subcommand("overfit", "sanity check: train a model on one fixed synthetic batch");
  overfit->add_option("--config", config, "model YAML")->required();
  overfit->add_option("--stage", stage, "loss weights: all | ex | pl | ft | bc")
      ->check(CLI::IsMember({"all", "ex", "pl", "ft", "bc"}));
  overfit->add_option("--steps", steps, "optimiser steps")->check(plex::cli::WholeNumber(1));
  overfit->add_option("--batch", batch, "batch size")->check(plex::cli::WholeNumber(1));
  overfit->add_option("--lr", lr, "AdamW learning rate")->check(plex::cli::Positive());
  overfit->add_option("--threads", threads, "torch intra-op threads")->check(plex::cli::WholeNumber(1, 1024));

  std::vector<plex::cli::Command> commands;
  plex::cli::AddEnvsCommands(app, &commands);
  plex::cli::AddDataCommands(app, &commands);
  plex::cli::AddFramesCommands(app, &commands);
  plex::cli::AddTrainCommands(app, &commands);
  plex::cli::AddExportCommands(app, &commands);
  plex::cli::AddReferenceCommands(app, &commands);
  plex::cli::AddEvalCommands(app, &commands);

  if (const int status = plex::cli::Parse(app, argc, argv, "plex"); status >= 0) return status;
  if (debug) plex::SetDebugOutput(true);
  try {
    if (summary->parsed()) {
      if (!list && config.empty()) throw plex::UserError("model-summary: --config FILE is required (or --list)");
      return ModelSummary(config, list);
    }
    if (overfit->parsed()) return Overfit(config, stage, steps, batch, lr, threads);
    return plex::cli::Dispatch(commands, "plex");
  } catch (const plex::UserError& e) {
    std::cerr << "plex: " << e.what() << "\n";
    return 2;
  } catch (const c10::Error& e) {
    std::cerr << "plex: " << (plex::DebugOutput() ? e.what() : e.what_without_backtrace()) << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "plex: error: " << plex::DescribeError(e) << "\n";
    return 1;
  }
  return 0;
}
