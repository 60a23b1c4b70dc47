#include "datasets/io/gen_data.h"

#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>

#include "datasets/io/robomimic.h"
#include "envs/registry.h"
#include "envs/rollout.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/core/hash.h"
#include "plex/core/progress.h"

namespace plex::datasets {
namespace {

namespace fs = std::filesystem;

using Json = nlohmann::ordered_json;  // keys in the order written, as files always had them

// JSON has no NaN or infinity: a non-finite number is written as null (readers: the task name
// of env_args is a string or absent, see TrajectoryStore; the settings of a resumed file are
// compared as JSON values, so null matches null).
Json Number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

// Settings that define a file's content: a resumed run must match them.
std::string GenSettings(const GenDataOptions& o, const std::string& task, double noise) {
  return Json{{"kind", o.kind},
              {"suite", o.suite},
              {"task", task},
              {"episodes", o.episodes},
              {"noise_std", Number(noise)},
              {"seed", o.seed},
              {"image_size", o.image_size},
              {"cameras", o.cameras},
              {"max_episode_steps", o.max_episode_steps},
              {"valid_fraction", Number(o.valid_fraction)},
              {"next_obs", o.next_obs},
              {"stop_after_success", 10},
              {"version", SuiteVersion(o.suite)}}
      .dump();
}

// Whether the settings `found` in an existing file are `settings`: equal as JSON values, so a
// file written by an earlier version (other spacing, numbers as %.17g) still matches. Text
// that is not JSON (an old file's "nan") never matches.
bool SameSettings(const std::string& found, const std::string& settings) {
  const auto a = nlohmann::json::parse(found, nullptr, /*allow_exceptions=*/false);
  return !a.is_discarded() && a == nlohmann::json::parse(settings);
}

struct Progress {
  std::mutex mu;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  bool tty = isatty(2);
  bool enabled = true;
  int64_t done = 0, total = 0, steps = 0, last_line = -1;
  void Tick(const std::string& label, int64_t episode_steps) {
    std::lock_guard<std::mutex> lock(mu);
    ++done;
    steps += episode_steps;
    if (!enabled) return;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double rate = done / std::max(el, 1e-9);
    const int width = 24;
    const int fill = static_cast<int>(width * done / std::max<int64_t>(total, 1));
    char line[256];
    std::snprintf(line, sizeof(line), "[%s%s] %lld/%lld episodes  %s  %.2f ep/s  %.0f steps/s  elapsed %s  ETA %s",
                  std::string(fill, '#').c_str(), std::string(width - fill, '.').c_str(), static_cast<long long>(done),
                  static_cast<long long>(total), label.c_str(), rate, steps / std::max(el, 1e-9),
                  FormatDuration(el, DurationStyle::kClock).c_str(),
                  FormatDuration(SecondsLeft(total - done, rate), DurationStyle::kClock).c_str());
    if (tty) {
      std::fprintf(stderr, "\r%s\033[K", line);
      if (done == total) std::fprintf(stderr, "\n");
    } else {
      const int64_t decile = 10 * done / std::max<int64_t>(total, 1);
      if (decile != last_line || done == total) {
        last_line = decile;
        std::fprintf(stderr, "%s\n", line);
      }
    }
  }
};

}  // namespace

const char* SuiteVersion(const std::string& suite) {
  return suite == "panda" ? "plex-envs-panda 0.1" : "plex-envs-sawyer 0.1";
}

uint64_t EpisodeSeed(uint64_t seed, const std::string& key, int episode) {
  return SplitMix64(SplitMix64(seed) ^ SeedHash(key) ^ SplitMix64(static_cast<uint64_t>(episode) + 0x1234567ull));
}

GenDataReport GenerateData(const GenDataOptions& options) {
  GenDataOptions o = options;
  if (o.cameras.empty())
    o.cameras = o.suite == "panda" ? std::vector<std::string>{"agentview", "robot0_eye_in_hand"}
                                   : std::vector<std::string>{"corner"};
  if (o.suite != "sawyer" && o.suite != "panda")
    throw plex::UserError("gen-data: unknown suite '" + o.suite + "' (suites: sawyer, panda)");
  if (o.kind != "video" && o.kind != "play" && o.kind != "target")
    throw plex::UserError("gen-data: --kind must be video, play or target, not '" + o.kind + "'");
  if (o.episodes <= 0) throw plex::UserError("gen-data: --episodes must be positive");
  if (o.out_dir.empty()) throw plex::UserError("gen-data: --out DIR is required");
  if (o.shard_count < 1 || o.shard_rank < 0 || o.shard_rank >= o.shard_count)
    throw plex::UserError("gen-data: shard " + std::to_string(o.shard_rank) + " of " + std::to_string(o.shard_count) +
                          " does not exist");
  const double noise = o.noise_std >= 0 ? o.noise_std : (o.kind == "play" ? 1.0 : 0.0);
  const auto tasks = plex::envs::ResolveTasks(o.tasks);
  for (const auto& t : tasks)
    if (plex::envs::SuiteOf(t) != o.suite)
      throw plex::UserError("gen-data: task '" + t + "' belongs to suite '" + plex::envs::SuiteOf(t) + "', not '" +
                            o.suite + "' (--suite)");
  // every task must be registered before anything runs (the suite grows as tasks land)
  std::vector<std::string> missing;
  for (const auto& t : tasks) {
    try {
      plex::envs::MakeExpert(t);
    } catch (const plex::UserError&) {
      missing.push_back(t);
    }
  }
  if (!missing.empty()) {
    std::string m;
    for (const auto& t : missing) m += (m.empty() ? "" : ", ") + t;
    throw plex::UserError("gen-data: " + std::to_string(missing.size()) + " of " + std::to_string(tasks.size()) +
                          " selected tasks are not registered yet: " + m + " (see `plex envs list`)");
  }
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) throw plex::UserError("gen-data: cannot create '" + o.out_dir + "': " + ec.message());

  // a temporary file left by an interrupted run is never resumed from: removed, unless the
  // process that writes it is still running (other ranks' files in progress are kept that way;
  // rank 0 alone looks)
  if (o.shard_rank == 0)
    for (const auto& line : RecoverAtomic(o.out_dir))
      if (o.progress) std::fprintf(stderr, "%s\n", line.c_str());

  const int threads = o.threads > 0 ? o.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  GenDataReport report;
  const auto t0 = std::chrono::steady_clock::now();
  Progress progress;
  progress.enabled = o.progress;

  struct Job {
    std::string task, path, settings;
  };
  std::vector<Job> jobs;
  for (size_t ti = 0; ti < tasks.size(); ++ti) {
    if (static_cast<int>(ti % o.shard_count) != o.shard_rank) continue;  // another rank's file
    const auto& task = tasks[ti];
    const std::string path = (fs::path(o.out_dir) / (task + ".hdf5")).string();
    const std::string settings = GenSettings(o, task, noise);
    if (fs::exists(path)) {
      std::string found;
      try {
        RobomimicReader r(path);  // validates the file
        h5::Handle f = h5::OpenFile(path, false);
        h5::Handle data = h5::OpenGroup(f.id(), "data", path);
        found = h5::ReadStringAttr(data.id(), "plex_gen", path).value_or("");
      } catch (const plex::UserError& e) {
        throw plex::UserError("gen-data: " + path + " exists but cannot be read (" + e.what() +
                              "); delete it to regenerate");
      }
      if (!SameSettings(found, settings))
        throw plex::UserError("gen-data: " + path + " exists with other settings (" + found +
                              "); delete it or use another --out");
      report.skipped.push_back(path);
      if (o.progress) std::fprintf(stderr, "%s: done already, skipped\n", path.c_str());
      continue;
    }
    jobs.push_back({task, path, settings});
  }
  progress.total = static_cast<int64_t>(jobs.size()) * o.episodes;

  for (size_t j = 0; j < jobs.size(); ++j) {
    const Job& job = jobs[j];
    const std::string label = job.task + " (" + std::to_string(j + 1) + "/" + std::to_string(jobs.size()) + ")";
    plex::envs::EnvConfig ec_cfg;
    ec_cfg.task = job.task;
    ec_cfg.render = true;
    ec_cfg.image_size = o.image_size;
    ec_cfg.cameras = o.cameras;
    ec_cfg.max_episode_steps = o.max_episode_steps;

    std::string model_xml;
    Json env_kwargs;
    {
      auto env = plex::envs::MakeEnv(ec_cfg);
      const auto& s = env->spec();
      model_xml = plex::envs::SceneXmlOf(*env);
      env_kwargs = Json{{"suite", s.suite},
                        {"task", s.task},
                        {"image_size", o.image_size},
                        {"cameras", s.cameras},
                        {"max_episode_steps", s.max_episode_steps},
                        {"control_dt", Number(s.control_dt)},
                        {"action_dim", s.action_dim},
                        {"proprio_dim", s.proprio_dim},
                        {"state_dim", s.state_dim}};
    }
    WriterOptions wo;
    // env type 100: not one of Robomimic's (1 robosuite, 2 gym, 3 ig_momart); our suite
    wo.env_args =
        Json{{"env_name", job.task}, {"env_version", SuiteVersion(o.suite)}, {"type", 100}, {"env_kwargs", env_kwargs}}
            .dump();
    wo.gzip = o.gzip;
    wo.data_attrs["plex_gen"] = job.settings;
    wo.data_attrs["image_convention"] = "RGB uint8 [N,H,W,3], row 0 = top of the picture, not mirrored";
    RobomimicWriter writer(job.path, wo);

    std::atomic<int> next{0};
    std::atomic<int64_t> steps{0}, successes{0};
    std::mutex err_mu;
    std::string error;
    auto worker = [&] {
      try {
        auto env = plex::envs::MakeEnv(ec_cfg);
        auto expert = plex::envs::MakeExpert(job.task);
        const auto& spec = env->spec();
        plex::envs::RolloutOptions ro;
        ro.noise_std = noise;
        ro.stop_after_success = 10;
        for (int i; (i = next++) < o.episodes;) {
          const uint64_t seed = EpisodeSeed(o.seed, o.kind + ":" + job.task, i);  // play and target differ
          Episode e;
          e.name = "demo_" + std::to_string(i);
          // the simulator state before the first action: a reset with the same seed is the
          // same state RunExpertEpisode starts from
          env->Reset(seed);
          std::vector<double> sim = env->SimState();
          auto add_obs = [&](const plex::envs::Observation& ob, std::map<std::string, ImageSeq>* im,
                             std::map<std::string, LowDim>* ld) {
            for (size_t c = 0; c < spec.cameras.size() && c < ob.images.size(); ++c) {
              ImageSeq& s = (*im)[spec.cameras[c] + "_image"];
              s.height = ob.images[c].height;
              s.width = ob.images[c].width;
              s.data.insert(s.data.end(), ob.images[c].rgb.begin(), ob.images[c].rgb.end());
            }
            // named keys (Robosuite's robot0_eef_pos, ...) where the suite has them; the whole
            // vectors as proprio and state otherwise
            for (const auto& k : spec.lowdim_keys) {
              const auto& src = k.source == "proprio" ? ob.proprio : ob.state;
              LowDim& l = (*ld)[k.name];
              l.dim = k.dim;
              l.data.insert(l.data.end(), src.begin() + k.offset, src.begin() + k.offset + k.dim);
            }
            if (spec.lowdim_keys.empty()) {
              LowDim& p = (*ld)["proprio"];
              p.dim = static_cast<int64_t>(ob.proprio.size());
              p.data.insert(p.data.end(), ob.proprio.begin(), ob.proprio.end());
            }
            LowDim& st = (*ld)["state"];
            st.dim = static_cast<int64_t>(ob.state.size());
            st.data.insert(st.data.end(), ob.state.begin(), ob.state.end());
          };
          const auto stats =
              plex::envs::RunExpertEpisode(*env, *expert, seed, ro, [&](const plex::envs::RecordedStep& s) {
                add_obs(*s.obs, &e.images, &e.lowdim);
                if (o.next_obs) add_obs(s.result->obs, &e.next_images, &e.next_lowdim);
                e.actions.dim = static_cast<int64_t>(s.action->size());
                e.actions.data.insert(e.actions.data.end(), s.action->begin(), s.action->end());
                e.states.dim = static_cast<int64_t>(sim.size());
                e.states.data.insert(e.states.data.end(), sim.begin(), sim.end());
                sim = env->SimState();
                e.rewards.push_back(s.result->reward);
                e.dones.push_back(s.result->terminated || s.result->truncated);
                e.successes.push_back(s.result->success);
                ++e.length;
              });
          if (!e.dones.empty()) e.dones.back() = 1;  // robomimic: done on the last step
          e.success = stats.success;
          e.model_file = model_xml;
          e.ep_meta = Json{{"task", job.task},           {"episode", i},   {"seed", seed},
                           {"noise_std", Number(noise)}, {"kind", o.kind}, {"first_success", stats.first_success}}
                          .dump();
          writer.Add(e);
          steps += e.length;
          successes += stats.success;
          progress.Tick(label, e.length);
        }
      } catch (const std::exception& ex) {
        std::lock_guard<std::mutex> lock(err_mu);
        if (error.empty()) error = ex.what();
        next = o.episodes;
      }
    };
    std::vector<std::thread> pool;
    for (int t = 0; t < std::min(threads, o.episodes); ++t) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
    if (!error.empty()) throw plex::UserError("gen-data: " + job.task + ": " + error);  // writer removes its temp file
    std::vector<std::string> names;
    for (int i = 0; i < o.episodes; ++i) names.push_back("demo_" + std::to_string(i));
    writer.Finish(SplitMasks(names, o.valid_fraction, o.seed));
    report.written.push_back(job.path);
    report.episodes += o.episodes;
    report.steps += steps;
    report.successes += successes;
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

}  // namespace plex::datasets
