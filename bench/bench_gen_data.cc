// gen-data throughput at each worker-thread count, two tables:
//   gen-data     episodes/s of GenerateData (rollouts, rendering, gzip, HDF5 writes) for one
//                task, every run into a fresh directory
//   writer only  the same episodes read back and written again by RobomimicWriter::Add from
//                T threads: gzip and HDF5 writes without rollouts, the part one lock serialised
//                before the workers compressed their chunks themselves
// `--repeat N` keeps the fastest of N runs per thread count (a busy machine slows some runs,
// never speeds one up).
//   bench_gen_data [--task stick-pull] [--kind play] [--episodes 8] [--threads 1,2] [--size 84]
//                  [--gzip 4] [--max-steps 0] [--repeat 1] [--dir /tmp]
#include <CLI/CLI.hpp>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "datasets/io/gen_data.h"
#include "datasets/io/robomimic.h"
#include "envs/core/renderer.h"

namespace {

using plex::datasets::Episode;

// Every demo of a gen-data file, with next_obs as gen-data writes it (obs shifted by a step).
std::vector<Episode> ReadBack(const std::string& path) {
  plex::datasets::RobomimicReader r(path);
  plex::datasets::ReadOptions o;
  o.read_states = true;
  for (const auto& k : r.info().demos.at(0).keys) {
    if (k.path.rfind("obs/", 0) != 0) continue;
    (k.dtype == "uint8" && k.shape.size() == 4 ? o.image_keys : o.lowdim_keys).push_back(k.path.substr(4));
  }
  std::vector<Episode> out;
  for (size_t i = 0; i < r.size(); ++i) {
    Episode e = r.Read(i, o);
    for (auto [k, v] : e.images) {
      v.data.erase(v.data.begin(), v.data.begin() + v.frame_bytes());
      v.data.insert(v.data.end(), e.images.at(k).data.end() - v.frame_bytes(), e.images.at(k).data.end());
      e.next_images[k] = std::move(v);
    }
    for (auto [k, v] : e.lowdim) {
      v.data.erase(v.data.begin(), v.data.begin() + v.dim);
      v.data.insert(v.data.end(), e.lowdim.at(k).data.end() - v.dim, e.lowdim.at(k).data.end());
      e.next_lowdim[k] = std::move(v);
    }
    out.push_back(std::move(e));
  }
  return out;
}

// Seconds to Add() `episodes` to a new file from `threads` threads and Finish() it.
double WriteSeconds(const std::vector<Episode>& episodes, int threads, int gzip, const std::string& path) {
  plex::datasets::WriterOptions wo;
  wo.gzip = gzip;
  const auto t0 = std::chrono::steady_clock::now();
  plex::datasets::RobomimicWriter w(path, wo);
  std::atomic<size_t> next{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&] {
      for (size_t i; (i = next++) < episodes.size();) w.Add(episodes[i]);
    });
  for (auto& t : pool) t.join();
  std::vector<std::string> names;
  for (const auto& e : episodes) names.push_back(e.name);
  w.Finish(plex::datasets::SplitMasks(names, 0.1, 0));
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  plex::datasets::GenDataOptions o;
  o.tasks = "stick-pull";  // play episodes run the whole 500-step horizon: 8 x 500 steps
  o.kind = "play";
  o.episodes = 8;
  o.progress = false;
  std::vector<int> threads = {1, 2};
  int repeat = 1;
  std::string dir = std::filesystem::temp_directory_path().string();
  CLI::App app{"gen-data episodes/s at each worker-thread count"};
  app.option_defaults()->always_capture_default();
  app.add_option("--task", o.tasks, "one task (or a list: each is a file)");
  app.add_option("--kind", o.kind, "video | play | target");
  app.add_option("--episodes", o.episodes, "episodes per task")->check(CLI::Range(1, 1 << 20));
  app.add_option("--threads", threads, "worker-thread counts to measure")->delimiter(',');
  app.add_option("--size", o.image_size, "image side in pixels")->check(CLI::Range(8, 512));
  app.add_option("--gzip", o.gzip, "gzip level, 0 = none")->check(CLI::Range(0, 9));
  app.add_option("--max-steps", o.max_episode_steps, "episode horizon (0: the suite's)")->check(CLI::Range(0, 1 << 20));
  app.add_option("--repeat", repeat, "runs per thread count; the fastest is shown")->check(CLI::Range(1, 100));
  app.add_option("--dir", dir, "where the runs write (removed afterwards)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  const std::string root = (std::filesystem::path(dir) / ("bench_gen_data-" + std::to_string(::getpid()))).string();
  std::printf("gen-data %s --kind %s --episodes %d, %dx%d, gzip %d, renderer %s, %u cores\n", o.tasks.c_str(),
              o.kind.c_str(), o.episodes, o.image_size, o.image_size, o.gzip, plex::envs::Renderer::Backend(),
              std::max(1u, std::thread::hardware_concurrency()));
  std::printf("%8s %10s %10s %12s %10s %9s\n", "threads", "seconds", "ep/s", "steps/s", "MiB", "speedup");
  double base = 0;
  for (int t : threads) {
    plex::datasets::GenDataReport best;
    double mib = 0;
    for (int r = 0; r < repeat; ++r) {
      o.threads = t;
      o.out_dir = root + "/t" + std::to_string(t) + "-" + std::to_string(r);
      const auto report = plex::datasets::GenerateData(o);
      if (r == 0 || report.seconds < best.seconds) best = report;
      std::uintmax_t bytes = 0;
      for (const auto& f : report.written) bytes += std::filesystem::file_size(f);
      mib = bytes / 1048576.0;
      std::filesystem::remove_all(o.out_dir);
    }
    const double eps = best.episodes / best.seconds;
    if (base == 0) base = eps;
    std::printf("%8d %10.2f %10.2f %12.0f %10.1f %8.2fx\n", t, best.seconds, eps, best.steps / best.seconds, mib,
                eps / base);
    std::fflush(stdout);
  }

  // the writer alone, on the episodes of one more run
  o.threads = 0;
  o.out_dir = root + "/episodes";
  const auto report = plex::datasets::GenerateData(o);
  std::vector<Episode> episodes;
  for (const auto& f : report.written)
    for (auto& e : ReadBack(f)) {
      e.name = "demo_" + std::to_string(episodes.size());
      episodes.push_back(std::move(e));
    }
  double raw = 0;
  for (const auto& e : episodes) {
    for (const auto& [k, v] : e.images) raw += 2.0 * v.data.size();  // obs and next_obs
    for (const auto& [k, v] : e.lowdim) raw += 2.0 * 8 * v.data.size();
    raw += 8.0 * (e.actions.data.size() + e.states.data.size() + 3 * e.rewards.size());
  }
  std::printf("\nwriter only: Add() of the %zu episodes (%.1f MiB raw) from T threads, then Finish()\n",
              episodes.size(), raw / 1048576.0);
  std::printf("%8s %10s %10s %12s %9s\n", "threads", "seconds", "ep/s", "raw MiB/s", "speedup");
  base = 0;
  for (int t : threads) {
    double best = 0;
    for (int r = 0; r < repeat; ++r) {
      const double s = WriteSeconds(episodes, t, o.gzip, root + "/write.hdf5");
      best = r == 0 ? s : std::min(best, s);
      std::filesystem::remove(root + "/write.hdf5");
    }
    if (base == 0) base = best;
    std::printf("%8d %10.2f %10.2f %12.1f %8.2fx\n", t, best, episodes.size() / best, raw / 1048576.0 / best,
                base / best);
    std::fflush(stdout);
  }
  std::filesystem::remove_all(root);
  return 0;
}
