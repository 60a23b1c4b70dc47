#include "plex/experiment/protocol.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/distributed/group.h"
#include "plex/report/stats.h"
#include "plex/training/trainer.h"

namespace plex::experiment {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::shared_ptr<distributed::Group>& GroupSlot() {
  static std::shared_ptr<distributed::Group> group;
  return group;
}

std::string EvalCsv(const std::string& dir, int iteration) {
  char name[48];
  std::snprintf(name, sizeof name, "eval_iter_%03d", iteration);
  return JoinPath(dir, name);
}

// The checkpoint a finished run hands on: its best (by validation, or by evaluation score) or
// its latest. done.json files written before "latest" was recorded name only the best.
std::string HandedOn(const json& done, const std::string& dir, const std::string& handoff) {
  if (handoff == "best") return done.at("checkpoint").get<std::string>();
  if (handoff != "latest") throw UserError("handoff: '" + handoff + "' (valid: latest, best)");
  return done.contains("latest") ? done.at("latest").get<std::string>()
                                 : JoinPath(JoinPath(dir, "checkpoints"), "latest");
}

std::string Stage(const StageSpec& s, const training::TrainerOptions::IterationCallback& on_iteration) {
  const std::string done = JoinPath(s.dir, "done.json");
  training::RunConfig run;
  run.model = s.model;
  run.model.seed = s.seed;
  run.data = s.sampler;
  run.data.seed = s.seed;
  run.data.datasets = s.datasets;
  run.train = s.train;
  run.train.seed = s.seed;
  run.train.cache_dir = s.cache_dir;
  run.Validate(s.dir);
  if (fs::exists(done)) {
    // a finished run is reused only if it was made with this very config, compared as text: a
    // key added since then may have changed what its default does (model.tune's reference rule
    // did), so an old run is never taken for a new one
    if (ReadFile(JoinPath(s.dir, "config.yaml")) != ToYaml(run))
      throw UserError(s.dir + ": finished with a different config than this experiment's; use another --out");
    return HandedOn(json::parse(ReadFile(done)), s.dir, s.handoff);
  }
  training::TrainerOptions opt;
  opt.resume = true;
  opt.on_iteration = on_iteration;
  opt.command = "plex-experiment (" + s.dir + ")";
  opt.group = ExperimentGroup();
  Say("training " + run.train.stage + " -> " + s.dir);
  training::TrainResult r;
  {
    training::Trainer trainer(run, s.dir, opt);
    r = trainer.Run();
  }
  json j = {{"checkpoint", r.best_checkpoint},
            {"latest", r.latest_checkpoint},
            {"best_iteration", r.best_iteration},
            {"steps_per_s", r.steps_per_s}};
  json scores = json::array();
  for (const auto& it : r.iterations) scores.push_back(it.score ? json(*it.score) : json(nullptr));
  j["scores"] = scores;
  if (Lead()) WriteFileAtomic(done, j.dump(2) + "\n");
  Sync();  // done.json is there for every rank
  return HandedOn(j, s.dir, s.handoff);
}

}  // namespace

void UseGroup(std::shared_ptr<distributed::Group> group) { GroupSlot() = std::move(group); }
const std::shared_ptr<distributed::Group>& ExperimentGroup() { return GroupSlot(); }
bool Lead() { return !GroupSlot() || GroupSlot()->rank() == 0; }
void Sync() {
  if (GroupSlot()) GroupSlot()->Barrier();
}

std::string JoinPath(const std::string& a, const std::string& b) { return (fs::path(a) / b).string(); }

void Say(const std::string& line) {
  if (!Lead()) return;
  std::printf("[experiment] %s\n", line.c_str());
  std::fflush(stdout);
}

void GenerateDataLogged(const datasets::GenDataOptions& options, const std::string& what) {
  Say("data: " + what);
  datasets::GenDataOptions o = options;
  if (const auto& g = ExperimentGroup()) {  // the tasks split over the ranks; every rank needs every file
    o.shard_rank = g->rank();
    o.shard_count = g->size();
  }
  const auto rep = datasets::GenerateData(o);
  Sync();
  Say("  " + std::to_string(rep.written.size()) + " files written, " + std::to_string(rep.skipped.size()) +
      " already complete");
}

uint64_t EvalSeed(uint64_t base, uint64_t seed) { return base + 10000 * seed; }

std::string RunStage(const StageSpec& spec) { return Stage(spec, nullptr); }

ResultRow TrainEvaluated(const StageSpec& spec, const eval::EvalConfig& eval, int eval_every, const std::string& task,
                         const std::string& condition) {
  const int iterations = spec.train.iterations;
  auto on_iteration = [&](const training::IterationReport& r, const models::Policy& p) -> std::optional<double> {
    if (r.iteration % eval_every != 0 && r.iteration != iterations) return std::nullopt;
    const std::string name = EvalCsv(spec.dir, r.iteration);
    eval::EvalConfig e = eval;
    if (!e.video_episodes.empty()) e.video_dir = name + "_videos";
    const auto res = eval::Evaluate(p, e, ExperimentGroup().get());
    if (Lead()) {
      eval::WriteEpisodesCsv(res, name + ".csv");
      std::printf("[experiment] %s %s iteration %d: success %.1f%% (%.0f env steps/s)\n", condition.c_str(),
                  task.c_str(), r.iteration, 100 * res.success_rate, res.env_steps_per_s());
    }
    return res.success_rate;
  };
  Stage(spec, on_iteration);
  json j = json::parse(ReadFile(JoinPath(spec.dir, "done.json")));
  ResultRow row{task, condition, spec.seed, 0, eval.episodes, j.at("best_iteration"), "", 0, {}};
  double best = 0;
  for (const auto& s : j.at("scores")) {
    if (!s.is_number()) continue;
    best = std::max(best, s.get<double>());
    char b[16];
    std::snprintf(b, sizeof b, "%s%.2f", row.detail.empty() ? "" : " ", s.get<double>());
    row.detail += b;
  }
  row.success = best;
  if (row.best_iteration > 0) row.outcomes = ReadOutcomes(EvalCsv(spec.dir, row.best_iteration) + ".csv");
  return row;
}

std::string DiagnosticsLine(const std::string& run_dir) {
  const std::string path = JoinPath(run_dir, "diagnostics.json");
  if (!fs::exists(path)) return "no validation diagnostics (no held-out data)";
  const json d = json::parse(ReadFile(path));
  // `decimals` < 0: three significant digits (embedding MSEs span decades)
  auto num = [&](const char* k, int decimals) {
    if (!d.contains(k) || !d.at(k).is_number()) return std::string("-");
    const double v = d.at(k).get<double>();
    if (decimals >= 0) return stats::FormatNumber(v, decimals);
    char b[32];
    std::snprintf(b, sizeof b, "%.3g", v);
    return std::string(b);
  };
  std::string line;
  if (d.contains("action_mse")) {
    line += "held-out action MSE " + num("action_mse", 4) + " (best constant " + num("action_const_mse", 4) + "), R2 " +
            num("action_r2", 3) + " [";
    for (int k = 0; d.contains("action_r2_" + std::to_string(k)); ++k) {
      const std::string key = "action_r2_" + std::to_string(k);
      line += (k ? " " : "") + num(key.c_str(), 2);
    }
    line += "]";
  }
  if (d.contains("future_mse"))
    line += std::string(line.empty() ? "" : "; ") + "held-out future MSE " + num("future_mse", -1) +
            " (copy the current embedding " + num("future_copy_mse", -1) + ")";
  return line + " at iteration " + num("iteration", 0);
}

}  // namespace plex::experiment
