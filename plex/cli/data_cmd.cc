// plex data inspect FILE | plex gen-data ...: datasets from the command line (datasets/).
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include "datasets/io/gen_data.h"
#include "datasets/io/mw_layout.h"
#include "datasets/io/robomimic.h"
#include "plex/cli/commands.h"
#include "plex/core/error.h"
#include "plex/distributed/group.h"

namespace plex::cli {
namespace {

int Inspect(const std::string& path, bool all) {
  if (plex::datasets::IsMwLayout(path)) {
    std::cout << plex::datasets::MwLayoutReader(path).Inspect();
    return 0;
  }
  plex::datasets::RobomimicReader r(path);
  std::cout << plex::datasets::FormatInspect(r.info(), all);
  const auto problems = r.CheckAllDemos();
  if (problems.empty()) {
    std::cout << "checked all " << r.size() << " demos: keys, dtypes and shapes agree, values finite\n";
    return 0;
  }
  std::cout << std::flush;
  for (const auto& p : problems) std::cerr << "plex: " << p << "\n";
  std::cerr << "plex: " << path << ": " << problems.size() << " problem(s) found\n";
  return 2;
}

int GenData(plex::datasets::GenDataOptions o, double timeout_s) {
  // several ranks (--nproc, torchrun, srun): the tasks are split, the counts summed for rank 0
  plex::distributed::DistributedConfig dc;
  dc.timeout_s = timeout_s;
  auto group = plex::distributed::JoinFromEnvironment(dc, "cpu");
  if (group) {
    o.shard_rank = group->rank();
    o.shard_count = group->size();
    o.progress = o.progress && group->rank() == 0;
  }
  plex::datasets::GenDataReport r;
  try {
    r = plex::datasets::GenerateData(o);
  } catch (const std::exception& e) {
    if (group) group->ReportFailure(plex::DescribeError(e));
    throw;
  }
  for (const auto& p : r.written) std::printf("wrote %s\n", p.c_str());
  for (const auto& p : r.skipped) std::printf("skipped %s (complete)\n", p.c_str());
  if (group) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto n = group->SumValues({double(r.episodes), double(r.steps), double(r.successes)});
    r.episodes = static_cast<int64_t>(n[0]);
    r.steps = static_cast<int64_t>(n[1]);
    r.successes = static_cast<int64_t>(n[2]);
    r.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();  // the slowest rank
    if (group->rank() != 0) return 0;
  }
  if (r.episodes > 0)
    std::printf("%lld episodes, %lld steps, %.1f%% successful, %.1f s (%.0f steps/s)\n",
                static_cast<long long>(r.episodes), static_cast<long long>(r.steps), 100.0 * r.successes / r.episodes,
                r.seconds, r.steps / std::max(r.seconds, 1e-9));
  return 0;
}

}  // namespace

void AddDataCommands(CLI::App& app, std::vector<Command>* out) {
  auto* data = app.add_subcommand("data", "datasets: inspect Robomimic-format and PLEX Meta-World HDF5 files");
  data->require_subcommand(1);
  auto path = std::make_shared<std::string>();
  auto all = std::make_shared<bool>(false);
  auto* inspect = data->add_subcommand("inspect", "demos, lengths, keys with shapes and dtypes, masks, env_args");
  inspect->add_option("file", *path, "HDF5 file")->required();
  inspect->add_flag("--all", *all, "list every demo's length");
  out->push_back({inspect, [path, all] { return Inspect(*path, *all); }});

  auto o = std::make_shared<plex::datasets::GenDataOptions>();
  auto* gen = app.add_subcommand("gen-data", "expert demos / noisy play data, one Robomimic HDF5 file per task");
  gen->add_option("--suite", o->suite, "task suite")->check(CLI::IsMember({"sawyer", "panda"}));
  gen->add_option("--tasks", o->tasks, "task names (comma-separated), ml45-train, ml45-test or all");
  gen->add_option("--kind", o->kind, "video (clean MTVD) | play (noisy VMT) | target (clean TTD)")
      ->check(CLI::IsMember({"video", "play", "target"}));
  gen->add_option("--episodes", o->episodes, "episodes per task")->check(WholeNumber(1));
  gen->add_option("--noise-std", o->noise_std, "Gaussian action noise std (default: play 1.0, otherwise 0)")
      ->check(NonNegative());
  gen->add_option("--seed", o->seed, "seed; episode i of task t uses a seed derived from (seed, t, i)")->check(Seed());
  gen->add_option("--out", o->out_dir, "output directory (DIR/<task>.hdf5)")->required();
  gen->add_option("--threads", o->threads, "worker threads (0: every core)")->check(WholeNumber(0, 1024));
  gen->add_option("--image-size", o->image_size, "square image size")->check(WholeNumber(8, 512));
  gen->add_option("--cameras", o->cameras,
                  "cameras to record (sawyer: corner (default), topview, behind, side; panda: agentview and "
                  "robot0_eye_in_hand (default), frontview, birdview)")
      ->delimiter(',');
  gen->add_option("--max-steps", o->max_episode_steps, "episode horizon (0: the suite's, sawyer 500, panda 700)")
      ->check(WholeNumber(0));
  gen->add_option("--valid-fraction", o->valid_fraction, "share of demos in mask/valid")->check(InRange(0.0, 1.0));
  gen->add_option("--gzip", o->gzip, "gzip level, 0 = none")->check(WholeNumber(0, 9));
  gen->add_flag("!--no-next-obs", o->next_obs, "do not write next_obs/ (halves the file)");
  gen->add_flag("!--no-progress", o->progress, "no progress bar");
  auto nproc = std::make_shared<int>(0);
  auto timeout = std::make_shared<double>(3600);
  gen->add_option("--nproc", *nproc, "split the tasks over N local processes (torchrun and srun work too)")
      ->check(WholeNumber(1, 1024));
  gen->add_option("--timeout", *timeout, "seconds a rank waits for the others (several processes)")->check(Positive());
  out->push_back({gen, [o, nproc, timeout] {
                    return *nproc > 1 ? plex::distributed::LaunchSelf(*nproc) : GenData(*o, *timeout);
                  }});
}

}  // namespace plex::cli
