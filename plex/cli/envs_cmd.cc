// plex envs list | check | render | xml: the task suites from the command line.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <sstream>
#include <thread>
#include <tuple>

#include "envs/core/mujoco_util.h"
#include "envs/registry.h"
#include "envs/rollout.h"
#include "envs/video.h"
#include "plex/cli/commands.h"
#include "plex/core/csv.h"
#include "plex/core/error.h"
#include "plex/core/files.h"

namespace plex::cli {
namespace {

using plex::envs::EnvConfig;
using plex::envs::LabelColor;

constexpr const char* kCameras =
    "sawyer corner (default), topview, behind, side; panda frontview (default), agentview, robot0_eye_in_hand, "
    "birdview";

int List() {
  const auto tasks = plex::envs::ListTasks();
  std::printf("%-28s %-7s %-6s %s\n", "task", "suite", "split", "description");
  int sawyer = 0, test = 0, panda = 0;
  for (const auto& t : tasks) {
    std::printf("%-28s %-7s %-6s %s\n", t.name.c_str(), t.suite.c_str(), t.split.c_str(), t.description.c_str());
    sawyer += t.suite == "sawyer";
    test += t.suite == "sawyer" && t.split == "test";
    panda += t.suite == "panda";
  }
  std::printf("sawyer: %d tasks: %d ML45 test (target) tasks, %d ML45 train tasks\n", sawyer, test, sawyer - test);
  std::printf("panda: %d tasks (Robosuite-style, human-like demonstrators)\n", panda);
  return 0;
}

struct CheckArgs {
  std::string tasks = "all";
  int episodes = 50;
  double noise_std = 0.0;
  uint64_t seed = 0;
  int threads = 0;
  std::string csv;
  double min_success = -1;
};

struct TaskResult {
  std::string name;
  int successes = 0;
  long steps = 0;
  int episodes = 0;
  std::vector<int> lengths;     // per episode, for the spread (human-like demos vary widely)
  int Length(double q) const {  // the q-quantile of the episode lengths (nearest rank)
    std::vector<int> v = lengths;
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
  }
};

int Check(const CheckArgs& a) {
  const auto names = plex::envs::ResolveTasks(a.tasks);
  if (!a.csv.empty()) plex::CheckOutputFile(a.csv, {}, "--csv");
  std::vector<TaskResult> results(names.size());
  const int threads = a.threads > 0 ? a.threads : std::max(1u, std::thread::hardware_concurrency());
  std::atomic<size_t> next{0};
  std::mutex print_mu;
  const auto t0 = std::chrono::steady_clock::now();
  std::atomic<long> total_steps{0};
  std::string error;
  // one task per worker at a time; every episode's seed is seed + index, so the table does
  // not depend on the thread count
  auto worker = [&] {
    try {
      for (size_t i; (i = next++) < names.size();) {
        EnvConfig c;
        c.task = names[i];
        c.render = false;
        auto env = plex::envs::MakeEnv(c);
        auto expert = plex::envs::MakeExpert(names[i]);
        plex::envs::RolloutOptions opt;
        opt.noise_std = a.noise_std;
        TaskResult& r = results[i];
        r.name = names[i];
        for (int e = 0; e < a.episodes; ++e) {
          const auto s = plex::envs::RunExpertEpisode(*env, *expert, a.seed + e, opt);
          r.successes += s.success;
          r.steps += s.length;
          r.lengths.push_back(s.length);
          ++r.episodes;
        }
        total_steps += r.steps;
        std::lock_guard<std::mutex> lock(print_mu);
        const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::fprintf(stderr, "[%zu/%zu] %-28s %5.1f%%  (%.0f env steps/s)\n", i + 1, names.size(), r.name.c_str(),
                     100.0 * r.successes / r.episodes, total_steps / el);
      }
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(print_mu);
      error = e.what();
      next = names.size();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (!error.empty()) throw plex::UserError("envs check: " + error);

  std::printf("expert check: %d episodes per task, noise std %.3g, seeds %llu..%llu\n", a.episodes, a.noise_std,
              static_cast<unsigned long long>(a.seed), static_cast<unsigned long long>(a.seed + a.episodes - 1));
  std::printf("%-28s %-6s %9s %12s %22s\n", "task", "split", "success", "mean length", "length min/median/max");
  const auto listing = plex::envs::ListTasks();
  int below = 0;
  double mean = 0;
  for (const auto& r : results) {
    std::string split = "?";
    for (const auto& t : listing)
      if (t.name == r.name) split = t.split;
    const double rate = static_cast<double>(r.successes) / r.episodes;
    mean += rate / results.size();
    const std::string spread =
        std::to_string(r.Length(0)) + " / " + std::to_string(r.Length(0.5)) + " / " + std::to_string(r.Length(1));
    std::printf("%-28s %-6s %8.1f%% %12.1f %22s\n", r.name.c_str(), split.c_str(), 100 * rate,
                static_cast<double>(r.steps) / r.episodes, spread.c_str());
    below += a.min_success >= 0 && rate < a.min_success;
  }
  std::printf("mean success over %zu tasks: %.1f%%\n", results.size(), 100 * mean);
  if (!a.csv.empty()) {
    plex::CsvWriter csv(
        {"task", "episodes", "noise_std", "success_rate", "mean_length", "min_length", "median_length", "max_length"});
    const auto g = plex::NumberFormat::General();  // 6 significant digits, as the table always had
    for (const auto& r : results)
      csv.Row({r.name, r.episodes, plex::CsvCell(a.noise_std, g),
               plex::CsvCell(static_cast<double>(r.successes) / r.episodes, g),
               plex::CsvCell(static_cast<double>(r.steps) / r.episodes, g), r.Length(0), r.Length(0.5), r.Length(1)});
    csv.Write(a.csv);
  }
  if (below > 0) {
    std::fprintf(stderr, "envs check: %d task(s) below the required success rate %.2f\n", below, a.min_success);
    return 1;
  }
  return 0;
}

struct RenderArgs {
  std::string task;
  std::string out_png;
  std::string out_video;
  std::string camera;  // empty: sawyer corner, panda frontview
  int size = 256;
  uint64_t seed = 0;
  double noise_std = 0.0;
};

int Render(const RenderArgs& a) {
  if (a.out_png.empty() && a.out_video.empty())
    throw plex::UserError("envs render: give --out FILE.png and/or --video FILE.mp4");
  if (!a.out_png.empty()) plex::CheckOutputFile(a.out_png, {}, "--out");
  if (!a.out_video.empty()) plex::CheckOutputFile(a.out_video, {}, "--video");
  EnvConfig c;
  c.task = a.task;
  c.render = false;  // frames for people come from Render() at --size
  auto env = plex::envs::MakeEnv(c);
  auto expert = plex::envs::MakeExpert(a.task);
  const std::string camera = !a.camera.empty() ? a.camera : (env->spec().suite == "panda" ? "frontview" : "corner");
  try {  // the camera checked before the episode runs
    (void)env->Render(camera, 8, 8);
  } catch (const std::exception& e) {
    throw plex::UserError("--camera " + camera + ": " + e.what() + " (cameras: " + kCameras + ")");
  }
  std::vector<plex::envs::Image> frames;
  // the observation each action was chosen from, then the final state
  auto grab = [&] { frames.push_back(env->Render(camera, a.size, a.size)); };
  plex::envs::RolloutOptions opt;
  opt.noise_std = a.noise_std;
  std::vector<int> success_flags;
  const auto stats = plex::envs::RunExpertEpisode(*env, *expert, a.seed, opt, [&](const plex::envs::RecordedStep& s) {
    if (frames.empty()) grab();
    grab();
    success_flags.push_back(s.result->success);
  });
  const std::string verdict = stats.success ? "success" : "failure";
  std::printf("%s seed %llu: %s after %d steps (first success flag at step %d)\n", a.task.c_str(),
              static_cast<unsigned long long>(a.seed), verdict.c_str(), stats.length, stats.first_success);
  const auto color = stats.success ? LabelColor::kSuccess : LabelColor::kFailure;
  if (!a.out_png.empty()) {
    // a strip of four moments of the episode: start, one third, two thirds, end
    std::vector<plex::envs::LabelledFrame> picks;
    for (int k = 0; k < 4; ++k) {
      const size_t i = std::min(frames.size() - 1, k * (frames.size() - 1) / 3);
      picks.push_back({frames[i], "t=" + std::to_string(i), LabelColor::kPlain});
    }
    plex::envs::WriteLabelledStrip(a.out_png, picks, "                                " + a.task + ": " + verdict,
                                   color);
    std::printf("wrote %s\n", a.out_png.c_str());
  }
  if (!a.out_video.empty()) {
    std::vector<plex::envs::LabelledFrame> video;
    for (size_t i = 0; i < frames.size(); ++i) {
      const bool ok = i > 0 && success_flags[i - 1];
      video.push_back({std::move(frames[i]), a.task + "  t=" + std::to_string(i) + (ok ? "  success" : ""),
                       ok ? color : LabelColor::kPlain});
    }
    plex::envs::WriteLabelledVideo(a.out_video, video);
    std::printf("wrote %s (%zu frames)\n", a.out_video.c_str(), video.size());
  }
  return 0;
}

struct XmlArgs {
  std::string task;   // one task, written to `out`
  std::string tasks;  // or a selector (names, ml45-test, sawyer, panda, all), one file each in `out_dir`
  std::string out;
  std::string out_dir;
};

// One task's scene as MJCF that MuJoCo's own tools open (mujoco-simulate, mujoco-compile): the
// scene is compiled, and mj_saveLastXML writes the compiled model back out. The written file is
// compiled again and its sizes checked against the original, so a file that loads differently
// is an error here rather than a surprise in the viewer.
void WriteSceneXml(const std::string& task, const std::string& out) {
  EnvConfig c;
  c.task = task;
  c.render = false;
  const std::string xml = plex::envs::SceneXmlOf(*plex::envs::MakeEnv(c));
  if (xml.empty()) throw plex::UserError("envs xml: task " + task + " has no MJCF scene");
  // mj_saveLastXML saves MuJoCo's process-wide "last loaded" XML: load ours right before
  const auto model = plex::envs::LoadModelFromXml(xml, task);
  plex::WriteAtomically(out, [&](const std::string& tmp) {
    char err[1024] = {0};
    if (!mj_saveLastXML(tmp.c_str(), model.get(), err, sizeof err))
      throw plex::UserError(out + ": MuJoCo could not save the model of " + task + ": " + err);
  });
  char err[1024] = {0};
  const plex::envs::ModelPtr back(mj_loadXML(out.c_str(), nullptr, err, sizeof err));
  if (!back) throw plex::UserError(out + ": the saved MJCF of " + task + " does not compile: " + err);
  const mjModel& m = *model;
  for (auto [what, a, b] : {std::tuple{"bodies", m.nbody, back->nbody},
                            {"joints", m.njnt, back->njnt},
                            {"generalized coordinates", m.nq, back->nq},
                            {"degrees of freedom", m.nv, back->nv},
                            {"actuators", m.nu, back->nu},
                            {"geoms", m.ngeom, back->ngeom},
                            {"sites", m.nsite, back->nsite},
                            {"cameras", m.ncam, back->ncam}})
    if (a != b)
      throw plex::UserError(out + ": the saved MJCF of " + task + " compiles to " + std::to_string(b) + " " + what +
                            ", the scene has " + std::to_string(a));
  std::printf("wrote %s (%s: %d bodies, %d joints, %d actuators, %d cameras)\n", out.c_str(), task.c_str(), m.nbody,
              m.njnt, m.nu, m.ncam);
}

int Xml(const XmlArgs& a) {
  if (a.task.empty() == a.tasks.empty()) throw plex::UserError("envs xml: give --task NAME or --tasks SELECTOR");
  if (!a.task.empty()) {
    if (a.out.empty() || !a.out_dir.empty()) throw plex::UserError("envs xml --task: give --out FILE.xml");
    plex::CheckOutputFile(a.out, {}, "--out");
    WriteSceneXml(a.task, a.out);
    return 0;
  }
  if (a.out_dir.empty() || !a.out.empty()) throw plex::UserError("envs xml --tasks: give --out-dir DIR");
  const auto names = plex::envs::ResolveTasks(a.tasks);
  std::error_code ec;
  std::filesystem::create_directories(a.out_dir, ec);
  if (ec || !std::filesystem::is_directory(a.out_dir))
    throw plex::UserError(a.out_dir + ": cannot create the directory" + (ec ? ": " + ec.message() : ""));
  for (const auto& name : names) WriteSceneXml(name, a.out_dir + "/" + name + ".xml");
  std::printf("envs xml: %zu scenes in %s\n", names.size(), a.out_dir.c_str());
  return 0;
}

}  // namespace

void AddEnvsCommands(CLI::App& app, std::vector<Command>* out, bool nested) {
  CLI::App* envs = &app;
  if (nested) {
    envs = app.add_subcommand("envs", "task suites: list tasks, check experts, render episodes");
    envs->require_subcommand(1);
  }

  auto* list = envs->add_subcommand("list", "every registered task with its suite and ML45 split");
  out->push_back({list, [] { return List(); }});

  auto check_args = std::make_shared<CheckArgs>();
  auto* check = envs->add_subcommand("check", "expert success rate and episode length per task");
  check->add_option("--tasks", check_args->tasks,
                    "task names (comma-separated), ml45-train, ml45-test, sawyer, panda or all");
  check->add_option("--episodes", check_args->episodes, "episodes per task (seeds seed..seed+N-1)")
      ->check(WholeNumber(1));
  check
      ->add_option("--noise-std", check_args->noise_std,
                   "Gaussian action noise std (play data: 1.0 in the reference code, 0.5 in the paper's text)")
      ->check(NonNegative());
  check->add_option("--seed", check_args->seed, "first episode seed")->check(Seed());
  check->add_option("--threads", check_args->threads, "worker threads (0: all cores)")->check(WholeNumber(0, 1024));
  check->add_option("--csv", check_args->csv, "also write the table as CSV");
  check->add_option("--min-success", check_args->min_success, "exit 1 if any task is below this rate (0..1)")
      ->check(InRange(0, 1));
  out->push_back({check, [check_args] { return Check(*check_args); }});

  auto render_args = std::make_shared<RenderArgs>();
  auto* render = envs->add_subcommand("render", "a picture strip (PNG) and/or a video (MP4) of an expert episode");
  render->add_option("--task", render_args->task, "task name")->required();
  render->add_option("--out", render_args->out_png, "PNG: four moments of the episode side by side");
  render->add_option("--video", render_args->out_video, "MP4 of the whole episode, labelled success/failure");
  render->add_option("--camera", render_args->camera, std::string("camera: ") + kCameras);
  render->add_option("--size", render_args->size, "pixels per side")->check(WholeNumber(16, 1024));
  render->add_option("--seed", render_args->seed, "episode seed")->check(Seed());
  render->add_option("--noise-std", render_args->noise_std, "Gaussian action noise std")->check(NonNegative());
  out->push_back({render, [render_args] { return Render(*render_args); }});

  auto xml_args = std::make_shared<XmlArgs>();
  auto* xml =
      envs->add_subcommand("xml", "a task's scene as MJCF for MuJoCo's own tools (mujoco-simulate, mujoco-compile)");
  xml->add_option("--task", xml_args->task, "task name (with --out)");
  xml->add_option("--tasks", xml_args->tasks,
                  "task names (comma-separated), ml45-train, ml45-test, sawyer, panda or all (with --out-dir)");
  xml->add_option("--out", xml_args->out, "the MJCF file for --task");
  xml->add_option("--out-dir", xml_args->out_dir, "a directory for --tasks: one <task>.xml each");
  out->push_back({xml, [xml_args] { return Xml(*xml_args); }});
}

}  // namespace plex::cli
