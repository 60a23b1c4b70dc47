#include "plex/experiment/generalization.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>

#include "datasets/io/gen_data.h"
#include "envs/registry.h"
#include "plex/checkpoint/checkpoint.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/experiment/protocol.h"
#include "plex/report/stats.h"

namespace plex::experiment {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::vector<std::string> kConditions{"ex_zero_shot", "plex_zero_shot", "plex_ft_video", "plex_ft_full",
                                           "plex_bc"};

// The condition's name in tables and figures; `demos` is the target demos per task.
std::string Label(const std::string& condition, int demos) {
  const std::string n = std::to_string(demos);
  if (condition == "ex_zero_shot") return "EX-only zero-shot";
  if (condition == "plex_zero_shot") return "PLEX zero-shot";
  if (condition == "plex_ft_video") return "PLEX FT " + n + " video demos";
  if (condition == "plex_ft_full") return "PLEX FT " + n + " full demos";
  return "PLEX BC " + n + " full demos";
}

// Validation episodes are generated with a seed of their own: they never repeat a training episode.
uint64_t ValidSeed(uint64_t seed) { return seed ^ 0x5EED0F7A11D5ull; }

auto* const P = &JoinPath;

bool Has(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

struct Ctx {
  const GeneralizationConfig& cfg;
  std::string out, data_dir;
};

// One training stage of this experiment's model and windows in `dir`.
StageSpec Spec(const Ctx& c, const training::TrainConfig& train, std::vector<datasets::DatasetConfig> sets,
               uint64_t seed, const std::string& dir, const std::string& cache_dir) {
  StageSpec s;
  s.model = c.cfg.model;
  s.sampler = c.cfg.sampler;
  s.datasets = std::move(sets);
  s.train = train;
  s.seed = seed;
  s.dir = dir;
  s.cache_dir = cache_dir;
  return s;
}

// `video_dir`: where eval.video_episodes go for this evaluation.
eval::EvalConfig EvalFor(const Ctx& c, const std::string& task, const std::string& mode, uint64_t seed,
                         const std::string& video_dir) {
  eval::EvalConfig e = c.cfg.eval;
  if (!e.video_episodes.empty()) e.video_dir = video_dir;
  e.task = task;
  e.mode = mode;
  e.seed = EvalSeed(c.cfg.eval.seed, seed);  // each training seed is evaluated on its own episodes
  if (e.goal_source == "demos" && e.goal_demos.empty()) {
    // goals from the task's target demos: as many as there are
    e.goal_demos = P(P(c.data_dir, "target"), task + ".hdf5");
    e.goal_demos_count = std::min(e.goal_demos_count, c.cfg.data.target_episodes);
  }
  return e;
}

// Evaluates a checkpoint once (recorded in `record`, skipped when it exists).
ResultRow ZeroShot(const Ctx& c, const std::string& task, const std::string& condition, const std::string& ckpt,
                   const std::string& mode, uint64_t seed, const std::string& record) {
  ResultRow row{task, condition, seed, 0, 0, 0, "", 0, ""};
  if (!fs::exists(record)) {
    Say(condition + " on " + task + " (seed " + std::to_string(seed) + ")");
    const std::string stem = record.substr(0, record.size() - 5);  // without ".json"
    const auto res = eval::Evaluate(checkpoint::LoadPolicy(ckpt), EvalFor(c, task, mode, seed, stem + "_videos"),
                                    ExperimentGroup().get());
    if (Lead()) {
      eval::WriteEpisodesCsv(res, stem + "_episodes.csv");
      WriteFileAtomic(record, json({{"success", res.success_rate},
                                    {"episodes", res.episodes.size()},
                                    {"env_steps_per_s", res.env_steps_per_s()}})
                                      .dump(2) +
                                  "\n");
    }
    Sync();  // the record is there for every rank
  }
  json j = json::parse(ReadFile(record));
  row.success = j.at("success");
  row.episodes = j.at("episodes");
  row.outcomes = ReadOutcomes(record.substr(0, record.size() - 5) + "_episodes.csv");
  return row;
}

// A finetuning (or BC) run evaluated after every eval_every iterations; the best iteration counts.
ResultRow Finetuned(const Ctx& c, const std::string& task, const std::string& condition,
                    const training::TrainConfig& train, const std::string& init, const std::string& modality,
                    uint64_t seed, const std::string& dir, const std::string& cache_dir) {
  training::TrainConfig t = train;
  t.init = init;
  datasets::DatasetConfig d;
  d.path = P(P(c.data_dir, "target"), task + ".hdf5");
  d.modality = modality;
  d.max_per_task = c.cfg.data.target_episodes;
  d.split = c.cfg.finetune_on_all_demos ? "train" : "seeded";
  ResultRow row = TrainEvaluated(Spec(c, t, {d}, seed, dir, cache_dir), EvalFor(c, task, "plex", seed, ""),
                                 c.cfg.eval_every, task, condition);
  row.demos = c.cfg.data.target_episodes;
  return row;
}

}  // namespace

GeneralizationConfig::GeneralizationConfig() {
  for (auto [t, stage] : {std::pair{&ex, "ex"}, {&pl, "pl"}, {&ft, "ft"}, {&bc, "bc"}}) {
    t->stage = stage;
    t->tune = training::StageTune(stage);
  }
  // the paper's Meta-World schedules: pretraining 10 x 250, finetuning 10 x 100
  ft.iterations = bc.iterations = 10;
  ft.steps_per_iteration = bc.steps_per_iteration = 100;
  eval.goal_source = "demos";
  // PL goals: the first-success frame of the window's own trajectory, as the authors' sampler
  // does for video-only data (the paper does not say); `other` draws it from another demo of
  // the task, like the goals at evaluation
  sampler.goal_source = "same";
  sampler.valid_fraction = 0;  // validation comes from the separate validation episodes
}

void GeneralizationConfig::Check(ConfigChecker* c) const {
  for (auto [t, stage] : {std::pair{&ex, "ex"}, {&pl, "pl"}, {&ft, "ft"}, {&bc, "bc"}})
    c->Expect(t->stage == stage, std::string(stage) + ".stage",
              "must be '" + std::string(stage) + "', got '" + t->stage + "'");
  c->Expect(model.kind == "plex", "model.kind", "the generalisation experiment needs plex, got '" + model.kind + "'");
  // one process trains every stage, and thread counts are a process's setting (its main's)
  for (auto [t, stage] : {std::pair{&pl, "pl"}, {&ft, "ft"}, {&bc, "bc"}})
    c->Expect(t->threads == ex.threads, std::string(stage) + ".threads",
              "must equal ex.threads=" + std::to_string(ex.threads) + " (one process trains every stage), got " +
                  std::to_string(t->threads));
}

void GeneralizationConfig::Validate(const std::string& where) const { CheckConfig(*this, where, ""); }

GeneralizationConfig LoadGeneralizationConfig(const std::string& file, const std::vector<std::string>& overrides) {
  return LoadExperimentConfig<GeneralizationConfig>(file, overrides);
}

std::vector<ResultRow> RunGeneralization(const GeneralizationConfig& cfg, const std::string& out) {
  Ctx c{cfg, out, P(out, "data")};
  fs::create_directories(out);
  if (Lead()) WriteFileAtomic(P(out, "experiment.yaml"), ToYaml(cfg));

  // data: MTVD, VMT, TTD (skipped when complete)
  const auto& d = cfg.data;
  struct Gen {
    const char* kind;
    std::string dir;
    std::string tasks;
    int episodes;
    double noise;
    uint64_t seed;
  };
  for (const Gen& g :
       {Gen{"video", "video", d.video_tasks, d.video_episodes, 0.0, d.seed},
        Gen{"play", "play", d.target_tasks, d.play_episodes, d.play_noise_std, d.seed},
        Gen{"target", "target", d.target_tasks, d.target_episodes, 0.0, d.seed},
        Gen{"video", "video_valid", d.video_tasks, d.video_valid_episodes, 0.0, ValidSeed(d.seed)},
        Gen{"play", "play_valid", d.target_tasks, d.play_valid_episodes, d.play_noise_std, ValidSeed(d.seed)}}) {
    if (g.episodes == 0) continue;
    datasets::GenDataOptions o;
    o.tasks = g.tasks;
    o.kind = g.kind;
    o.episodes = g.episodes;
    o.noise_std = g.noise;
    o.seed = g.seed;
    o.out_dir = P(c.data_dir, g.dir);
    o.threads = d.threads;
    o.image_size = d.image_size;
    o.cameras = d.cameras;
    o.max_episode_steps = d.max_episode_steps;
    o.progress = false;
    GenerateDataLogged(o, g.dir + " (" + g.tasks + ", " + std::to_string(g.episodes) + " episodes per task)");
  }
  const auto targets = envs::ResolveTasks(d.target_tasks);
  // a pretraining set: every episode trains and the separate validation episodes are held
  // out, or (without them) the seeded valid_fraction split of one set
  auto datasets = [&](const std::string& kind, const std::string& modality, int valid_episodes) {
    datasets::DatasetConfig dc;
    dc.path = P(c.data_dir, kind);
    dc.modality = modality;
    if (valid_episodes == 0) return std::vector<datasets::DatasetConfig>{dc};
    dc.split = "train";
    datasets::DatasetConfig v = dc;
    v.path = P(c.data_dir, kind + "_valid");
    v.split = "valid";
    return std::vector<datasets::DatasetConfig>{dc, v};
  };

  std::vector<ResultRow> rows;
  ResultsOptions ro;
  ro.title = "Meta-World-style generalisation: success on the target tasks";
  ro.task_order = targets;
  for (size_t i = 0; i < kConditions.size(); ++i)
    if (Has(cfg.conditions, kConditions[i])) {
      ro.condition_order.push_back(kConditions[i]);
      ro.condition_labels.push_back(Label(kConditions[i], d.target_episodes));
    }
  // the paper's claims as paired comparisons: PLEX zero-shot over EX-only (C1), FT on video
  // demos over EX-only (C2, at least 2x), full demos against video-only ones (C3)
  for (auto [a, b] : {std::pair{"plex_zero_shot", "ex_zero_shot"},
                      {"plex_ft_video", "ex_zero_shot"},
                      {"plex_ft_video", "plex_zero_shot"},
                      {"plex_ft_full", "plex_ft_video"},
                      {"plex_bc", "plex_ft_full"}})
    if (Has(cfg.conditions, a) && Has(cfg.conditions, b)) ro.paired.push_back({a, b});
  auto publish = [&] {
    if (Lead()) WriteResults(rows, ro, P(out, "results"));
  };

  // the diagnostics of every pretraining run, one row per seed and stage
  stats::ResultsTable diag(
      {"seed", "stage", "action_mse", "action_const_mse", "action_r2", "future_mse", "future_copy_mse"});
  auto diagnose = [&](uint64_t seed, const std::string& stage, const std::string& dir) {
    Say(stage + " diagnostics (seed " + std::to_string(seed) + "): " + DiagnosticsLine(dir));
    const std::string f = P(dir, "diagnostics.json");
    json j = fs::exists(f) ? json::parse(ReadFile(f)) : json::object();
    auto cell = [&](const char* k) {  // 4 significant digits: embedding MSEs can be 1e-5
      if (!j.contains(k) || !j[k].is_number()) return std::string();
      char b[32];
      std::snprintf(b, sizeof b, "%.4g", j[k].get<double>());
      return std::string(b);
    };
    diag.AddRow({std::to_string(seed), stage, cell("action_mse"), cell("action_const_mse"), cell("action_r2"),
                 cell("future_mse"), cell("future_copy_mse")});
    if (Lead()) diag.WriteCsv(P(out, "diagnostics.csv"));
  };

  for (uint64_t seed : cfg.seeds) {
    const std::string sd = P(out, "seed_" + std::to_string(seed));
    const std::string cache = P(sd, "cache");
    auto ex_spec = Spec(c, cfg.ex, datasets("play", "visuomotor", d.play_valid_episodes), seed, P(sd, "ex"), cache);
    ex_spec.handoff = cfg.handoff;
    const std::string ex = RunStage(ex_spec);
    diagnose(seed, "ex", ex_spec.dir);
    std::string pl;
    auto need_pl = [&] {
      if (pl.empty()) {
        training::TrainConfig t = cfg.pl;
        t.init = ex;
        auto pl_spec = Spec(c, t, datasets("video", "video", d.video_valid_episodes), seed, P(sd, "pl"), cache);
        pl_spec.handoff = cfg.handoff;
        pl = RunStage(pl_spec);
        diagnose(seed, "pl", pl_spec.dir);
      }
      return pl;
    };
    training::TrainConfig ft_full = cfg.ft;
    ft_full.tune.executor = cfg.ft_full_executor;
    for (const auto& task : targets) {
      const std::string td = P(sd, task);
      fs::create_directories(td);
      for (const auto& cond : ro.condition_order) {
        if (cond == "ex_zero_shot")
          rows.push_back(ZeroShot(c, task, cond, ex, "ex_only", seed, P(td, cond + ".json")));
        else if (cond == "plex_zero_shot")
          rows.push_back(ZeroShot(c, task, cond, need_pl(), "plex", seed, P(td, cond + ".json")));
        else if (cond == "plex_ft_video")
          rows.push_back(Finetuned(c, task, cond, cfg.ft, need_pl(), "video", seed, P(td, cond), cache));
        else if (cond == "plex_ft_full")
          rows.push_back(Finetuned(c, task, cond, ft_full, need_pl(), "full", seed, P(td, cond), cache));
        else if (cond == "plex_bc")
          rows.push_back(Finetuned(c, task, cond, cfg.bc, "", "full", seed, P(td, cond), cache));
        Say(cond + " " + task + " seed " + std::to_string(seed) + ": success " +
            std::to_string(int(100 * rows.back().success + 0.5)) + "%");
        publish();
      }
    }
  }
  publish();
  return rows;
}

}  // namespace plex::experiment
