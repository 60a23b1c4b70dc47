// plex eval CHECKPOINT_DIR --task T ... [--nproc N]: closed-loop evaluation of a checkpoint (plex/eval), in
// one process or with its episodes split over the ranks of a job (docs/distributed.md).
#include <torch/torch.h>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <memory>

#include "plex/checkpoint/checkpoint.h"
#include "plex/cli/commands.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/core/runtime.h"
#include "plex/distributed/group.h"
#include "plex/eval/evaluator.h"

namespace plex::cli {
namespace {

struct EvalArgs {
  std::string checkpoint;
  std::string device = "cpu";
  std::string csv, json;
  int nproc = 0;
  double timeout_s = 3600;
  eval::EvalConfig config;
};

std::string ToJson(const eval::EvalResult& r, const EvalArgs& a) {
  nlohmann::json j;
  j["checkpoint"] = a.checkpoint;
  j["task"] = r.task;
  j["mode"] = a.config.mode;
  j["goal_source"] = a.config.goal_source;
  j["success_hold"] = a.config.success_hold;
  j["success_rate"] = r.success_rate;
  j["env_steps"] = r.env_steps;
  j["seconds"] = r.seconds;
  j["env_steps_per_s"] = r.env_steps_per_s();
  j["goal_fallbacks"] = r.goal_fallbacks;
  auto& eps = j["episodes"] = nlohmann::json::array();
  for (const auto& e : r.episodes)
    eps.push_back({{"episode", e.episode},
                   {"seed", e.seed},
                   {"success", e.success},
                   {"length", e.length},
                   {"first_success", e.first_success},
                   {"video", e.video}});
  return j.dump(2) + "\n";
}

int Eval(EvalArgs& a) {
  // every output path is checked before the (long) evaluation starts
  for (const auto& [path, what] : {std::pair{a.csv, "--csv"}, std::pair{a.json, "--json"}})
    if (!path.empty()) CheckOutputFile(path, {a.checkpoint, a.config.goal_demos}, what);
  if (!a.csv.empty() && a.csv == a.json) throw UserError("--csv and --json name the same file " + a.csv);
  torch::set_num_threads(a.config.threads);
  plex::SetBlasThreads(a.config.threads);
  torch::Device device(torch::kCPU);
  try {
    device = torch::Device(a.device);
  } catch (const c10::Error&) {
    throw UserError("--device: unknown device '" + a.device + "' (cpu, cuda, cuda:N)");
  }
  if (device.is_cuda() && !torch::cuda::is_available())
    throw UserError("--device " + a.device + ": this LibTorch build has no usable CUDA device (use --device cpu)");
  // ranks wait for the slowest one's episodes at the final gather: a long timeout
  distributed::DistributedConfig dc;
  dc.timeout_s = a.timeout_s;
  auto group = distributed::JoinFromEnvironment(dc, a.device);
  if (group && device.is_cuda() && !device.has_index())
    device = torch::Device(torch::kCUDA, static_cast<c10::DeviceIndex>(group->local_rank()));
  eval::EvalResult r;
  try {
    r = eval::Evaluate(checkpoint::LoadPolicy(a.checkpoint, device), a.config, group.get());
  } catch (const std::exception& e) {
    if (group) group->ReportFailure(DescribeError(e));
    throw;
  }
  if (group && group->rank() != 0) return 0;  // rank 0 reports and writes
  double length = 0;
  for (const auto& e : r.episodes) length += static_cast<double>(e.length) / r.episodes.size();
  std::printf("%s: %s, %zu episodes (seeds %llu..%llu), mode %s\n", a.checkpoint.c_str(), r.task.c_str(),
              r.episodes.size(), static_cast<unsigned long long>(a.config.seed),
              static_cast<unsigned long long>(a.config.seed + r.episodes.size() - 1), a.config.mode.c_str());
  std::printf("success rate %.1f%%  mean length %.1f  %.0f env steps/s (%lld steps in %.1f s)\n", 100 * r.success_rate,
              length, r.env_steps_per_s(), static_cast<long long>(r.env_steps), r.seconds);
  if (r.goal_fallbacks > 0)
    std::fprintf(stderr, "eval: %d goal demo(s) never succeeded; their last frame is the goal\n", r.goal_fallbacks);
  for (const auto& e : r.episodes)
    if (!e.video.empty()) std::printf("wrote %s\n", e.video.c_str());
  if (!a.csv.empty()) {
    eval::WriteEpisodesCsv(r, a.csv);
    std::printf("wrote %s\n", a.csv.c_str());
  }
  if (!a.json.empty()) {
    WriteFileAtomic(a.json, ToJson(r, a));
    std::printf("wrote %s\n", a.json.c_str());
  }
  return 0;
}

}  // namespace

void AddEvalCommands(CLI::App& app, std::vector<Command>* out) {
  auto a = std::make_shared<EvalArgs>();
  auto& c = a->config;
  auto* ev = app.add_subcommand("eval", "closed-loop success rate of a checkpoint on a task (the paper's protocol)");
  ev->add_option("checkpoint", a->checkpoint, "checkpoint directory (config.yaml + model.pt)")->required();
  ev->add_option("--task", c.task, "task name (see `plex envs list`)")->required();
  ev->add_option("--episodes", c.episodes, "episodes (env seeds seed..seed+N-1)")->check(WholeNumber(1));
  ev->add_option("--seed", c.seed, "env seed of episode 0")->check(Seed());
  ev->add_option("--max-steps", c.max_steps, "episode horizon (0: the suite's)")->check(WholeNumber(0));
  ev->add_option("--success-hold", c.success_hold, "consecutive success steps that make a success")
      ->check(WholeNumber(1));
  ev->add_option("--num-envs", c.num_envs, "environments side by side (one batched model call per step)")
      ->check(WholeNumber(1, 1024));
  ev->add_option("--threads", c.threads, "env stepping threads (also torch intra-op threads)")
      ->check(WholeNumber(1, 1024));
  ev->add_option("--mode", c.mode, "plex | ex_only")->check(CLI::IsMember({"plex", "ex_only"}));
  ev->add_option("--goal-source", c.goal_source, "expert | demos")->check(CLI::IsMember({"expert", "demos"}));
  ev->add_option("--goal-seed", c.goal_seed, "goal_source expert: seed of goal demo 0")->check(Seed());
  ev->add_option("--goal-demos-count", c.goal_demos_count, "distinct goal demos")->check(WholeNumber(1));
  ev->add_option("--goal-demos", c.goal_demos, "goal_source demos: a Robomimic file of the task");
  ev->add_option("--video-episodes", c.video_episodes, "episodes to record as MP4, e.g. 0,3")->delimiter(',');
  ev->add_option("--video-dir", c.video_dir, "where the videos go");
  ev->add_option("--video-size", c.video_size, "video frame size")->check(WholeNumber(16, 1024));
  ev->add_option("--device", a->device, "torch device (cpu, cuda, cuda:N)");
  ev->add_option("--csv", a->csv, "one row per episode");
  ev->add_option("--json", a->json, "summary and episodes as JSON");
  ev->add_option("--nproc", a->nproc, "split the episodes over N local processes")->check(WholeNumber(1, 1024));
  ev->add_option("--timeout", a->timeout_s, "seconds a rank waits for the others (several processes)")
      ->check(Positive());
  out->push_back({ev, [a] { return a->nproc > 1 ? distributed::LaunchSelf(a->nproc) : Eval(*a); }});
}

}  // namespace plex::cli
