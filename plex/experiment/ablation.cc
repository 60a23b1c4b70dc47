#include "plex/experiment/ablation.h"

#include <algorithm>
#include <filesystem>

#include "datasets/io/returns.h"
#include "datasets/io/robomimic.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/experiment/protocol.h"

namespace plex::experiment {

namespace fs = std::filesystem;

namespace {

const std::vector<std::string> kVariants{"plex_rel", "plex_abs", "dt_global", "dt_global_returns"};
const std::vector<std::string> kLabels{"PLEX, relative PE", "PLEX, absolute PE", "DT, global PE",
                                       "DT, global PE, returns"};

bool IsPlex(const std::string& variant) { return variant.rfind("plex_", 0) == 0; }

std::string DataFile(const std::string& out, const std::string& task) {
  return JoinPath(JoinPath(out, "data"), task + ".hdf5");
}

// The sampler of a variant's runs: lookahead per model; the returns keys only where returns are
// read, so the other runs (and their finished run directories) do not depend on them.
datasets::SamplerConfig VariantSampler(const AblationConfig& c, const std::string& variant) {
  const models::ModelConfig m = AblationModel(c, variant);
  datasets::SamplerConfig s = c.sampler;
  s.lookahead = IsPlex(variant) ? m.lookahead : 0;
  if (!m.condition_on_returns) {
    s.reward_type = datasets::SamplerConfig().reward_type;
    s.return_discount = datasets::SamplerConfig().return_discount;
  }
  return s;
}

}  // namespace

AblationConfig::AblationConfig() {
  train.stage = "bc";
  train.tune = training::StageTune("bc");
  // the paper's Robosuite BC schedule: 10 x 500 steps
  train.iterations = 10;
  train.steps_per_iteration = 500;
  train.valid_batches = 0;  // split: file with every demo in mask/train leaves no validation set
  // Robosuite runs mask actions only (proprio is real)
  plex_model.masked = {"action"};
  dt_model.kind = "dt";
  dt_model.masked = {"action"};
  dt_model.planner.position = "global";
  dt_model.planner.layers = 4;  // the paper's Robosuite DT
  dt_model.action_head.hidden_layers = 0;
  eval.goal_source = "demos";
  sampler.reward_type = "sparse";
  sampler.return_discount = 0.999;
}

int AblationConfig::max_ttd() const {
  return ttd_sizes.empty() ? 0 : *std::max_element(ttd_sizes.begin(), ttd_sizes.end());
}

models::ModelConfig AblationModel(const AblationConfig& c, const std::string& variant) {
  if (std::find(kVariants.begin(), kVariants.end(), variant) == kVariants.end())
    throw UserError("ablation: unknown variant '" + variant +
                    "' (valid: plex_rel, plex_abs, dt_global, dt_global_returns)");
  models::ModelConfig m = IsPlex(variant) ? c.plex_model : c.dt_model;
  // the cameras are the data's
  m.obs.image.cameras = c.data.cameras;
  m.obs.image.image_size = c.data.image_size;
  if (IsPlex(variant)) {
    m.planner.position = m.executor.position = variant == "plex_rel" ? "relative" : "absolute";
  } else {
    m.planner.position = "global";
    m.condition_on_returns = variant == "dt_global_returns";
  }
  return m;
}

datasets::DatasetConfig AblationDataset(const AblationConfig& c, const std::string& out, const std::string& task,
                                        int n) {
  datasets::DatasetConfig d;
  d.path = DataFile(out, task);
  d.modality = "full";
  d.image_keys = c.data.image_keys;
  if (d.image_keys.empty())  // gen-data's keys
    for (const auto& cam : c.data.cameras) d.image_keys.push_back(cam + "_image");
  d.camera_names = c.data.cameras;
  d.proprio_keys = c.data.proprio_keys;
  // gen-data wrote mask/train = every demo (valid_fraction 0): the file split keeps them in
  // file order, and the cap takes the first n
  d.split = "file";
  d.max_per_task = n;
  return d;
}

void AblationConfig::Check(ConfigChecker* c) const {
  c->Expect(train.stage == "bc", "train.stage", "must be 'bc' (training from scratch), got '" + train.stage + "'");
  c->Expect(train.init.empty(), "train.init", "must be empty: every variant trains from scratch");
  c->Expect(target_return_mode == "fixed" || target_return == 0, "target_return",
            "is read only with target_return_mode: fixed (the mode is '" + target_return_mode + "')");
  const int goals = eval.goal_source == "demos" && eval.goal_demos.empty() ? eval.goal_demos_count : 0;
  c->Expect(data.demos >= max_ttd() + goals, "data.demos",
            std::to_string(data.demos) + " demos per task, but the largest ttd size (" + std::to_string(max_ttd()) +
                ") plus the goal demos (eval.goal_demos_count " + std::to_string(goals) + ") need " +
                std::to_string(max_ttd() + goals));
  c->Expect(data.image_keys.empty() || data.image_keys.size() == data.cameras.size(), "data.image_keys",
            "one key per camera of data.cameras");
  for (const auto& v : variants) {
    const models::ModelConfig m = AblationModel(*this, v);
    const std::string key = IsPlex(v) ? "plex_model" : "dt_model";
    c->Expect(m.kind == (IsPlex(v) ? "plex" : "dt"), key + ".kind",
              std::string("must be ") + (IsPlex(v) ? "plex" : "dt") + ", got '" + m.kind + "'");
    c->CheckAt(key, m);  // as the variant trains it
    // the run this variant trains, with a placeholder file: the sections must agree
    training::RunConfig run;
    run.model = m;
    run.data = VariantSampler(*this, v);
    run.data.datasets = {AblationDataset(*this, "out", tasks.front(), ttd_sizes.front())};
    run.train = train;
    run.Validate(c->where() + " (variant " + v + ")");
  }
}

void AblationConfig::Validate(const std::string& where) const { CheckConfig(*this, where, ""); }

std::vector<double> AblationDemoReturns(const AblationConfig& c, const std::string& file, int n) {
  datasets::RobomimicReader reader(file);
  datasets::ReadOptions ro;
  ro.require_actions = false;
  ro.read_images = false;
  // every demo of the file, as the run's store loads them: the tail's bounds are the set's
  std::vector<datasets::RewardTrace> traces;
  for (size_t i = 0; i < reader.size(); ++i) {
    auto e = reader.Read(i, ro);
    traces.push_back({file + ": " + e.name, std::move(e.rewards), std::move(e.successes)});
  }
  if (static_cast<int>(traces.size()) < n)
    throw UserError(file + ": " + std::to_string(traces.size()) + " demos, the run trains on " + std::to_string(n));
  const auto rtg = datasets::ReturnsToGo(traces, c.sampler.reward_type, c.sampler.return_discount);
  std::vector<double> out;
  for (int i = 0; i < n; ++i) {
    if (rtg[i].empty()) throw UserError(traces[i].name + " is empty");
    out.push_back(rtg[i].front());
  }
  return out;
}

eval::EvalConfig AblationEval(const AblationConfig& cfg, const std::string& out, const std::string& task, int n,
                              const std::string& variant, uint64_t seed) {
  eval::EvalConfig e = cfg.eval;
  e.task = task;
  e.mode = "plex";
  e.seed = EvalSeed(cfg.eval.seed, seed);
  if (e.goal_source == "demos" && e.goal_demos.empty()) {
    e.goal_demos = DataFile(out, task);  // the demos after the training pool
    e.goal_demos_first = cfg.max_ttd();
  }
  e.return_scale = cfg.sampler.return_scale;
  if (!AblationModel(cfg, variant).condition_on_returns) return e;
  // deployment continues the training returns' convention
  e.reward_type = cfg.sampler.reward_type;
  e.return_discount = cfg.sampler.return_discount;
  e.target_return_draw = "fixed";
  if (cfg.target_return_mode == "fixed") {
    e.target_return = cfg.target_return;
    return e;
  }
  const auto returns = AblationDemoReturns(cfg, DataFile(out, task), n);
  const auto [lo, hi] = std::minmax_element(returns.begin(), returns.end());
  if (cfg.target_return_mode == "best_demo") {
    e.target_return = *hi;
  } else {  // demo_range: the reference's draw (util/evaluators.py, top_return_fraction 1)
    e.target_return_draw = "uniform";
    e.target_return_low = *lo;
    e.target_return_high = *hi;
  }
  return e;
}

AblationConfig LoadAblationConfig(const std::string& file, const std::vector<std::string>& overrides) {
  return LoadExperimentConfig<AblationConfig>(file, overrides);
}

std::vector<ResultRow> RunAblation(const AblationConfig& cfg, const std::string& out, bool finished_only) {
  cfg.Validate("ablation");
  if (finished_only && !fs::exists(JoinPath(out, "experiment.yaml")))
    throw UserError(out + ": no experiment here (no experiment.yaml) to report on");
  fs::create_directories(out);
  // the config the results files describe (processes sharing out by seed each wrote their own)
  if (Lead()) WriteFileAtomic(JoinPath(out, "experiment.yaml"), ToYaml(cfg));

  // data: one file per task, generated once
  const auto& d = cfg.data;
  datasets::GenDataOptions g;
  g.suite = d.suite;
  g.tasks.clear();
  for (const auto& t : cfg.tasks) g.tasks += (g.tasks.empty() ? "" : ",") + t;
  g.kind = "target";
  g.episodes = d.demos;
  g.seed = d.seed;
  g.out_dir = JoinPath(out, "data");
  g.threads = d.threads;
  g.image_size = d.image_size;
  g.cameras = d.cameras;
  g.max_episode_steps = d.max_episode_steps;
  g.valid_fraction = 0;  // mask/train = every demo: the runs take the first n of them
  g.progress = false;
  if (!finished_only)
    GenerateDataLogged(g, g.tasks + " (" + std::to_string(d.demos) + " demos per task, suite " + d.suite + ")");

  ResultsOptions ro;
  ro.title = "Positional-encoding ablation: success against target-task demos (BC from scratch)";
  ro.task_order = cfg.tasks;
  for (size_t i = 0; i < kVariants.size(); ++i)
    if (std::find(cfg.variants.begin(), cfg.variants.end(), kVariants[i]) != cfg.variants.end()) {
      ro.condition_order.push_back(kVariants[i]);
      ro.condition_labels.push_back(kLabels[i]);
    }
  // the paper's two claims, run by run: relative against absolute, and each PLEX against DT;
  // then what returns add to DT
  ro.paired = {{"plex_rel", "plex_abs"},
               {"plex_rel", "dt_global"},
               {"plex_abs", "dt_global"},
               {"dt_global_returns", "dt_global"}};
  std::vector<ResultRow> rows;
  auto publish = [&] {
    if (Lead()) WriteCurveResults(rows, ro, JoinPath(out, "results"));
  };

  const size_t total = cfg.seeds.size() * cfg.tasks.size() * cfg.ttd_sizes.size() * ro.condition_order.size();
  size_t visited = 0;
  for (uint64_t seed : cfg.seeds) {
    const std::string sd = JoinPath(out, "seed_" + std::to_string(seed));
    for (const auto& task : cfg.tasks) {
      for (int n : cfg.ttd_sizes) {
        for (const auto& variant : ro.condition_order) {
          StageSpec s;
          s.model = AblationModel(cfg, variant);
          s.sampler = VariantSampler(cfg, variant);
          s.datasets = {AblationDataset(cfg, out, task, n)};
          s.train = cfg.train;
          s.seed = seed;
          s.dir = JoinPath(JoinPath(JoinPath(sd, task), "n" + std::to_string(n)), variant);
          s.cache_dir = JoinPath(sd, "cache");
          ++visited;
          if (finished_only && !fs::exists(JoinPath(s.dir, "done.json"))) continue;
          const eval::EvalConfig e = AblationEval(cfg, out, task, n, variant, seed);
          Say("run " + std::to_string(visited) + "/" + std::to_string(total) + ": " + variant + " on " + task + ", " +
              std::to_string(n) + " demos, seed " + std::to_string(seed));
          rows.push_back(TrainEvaluated(s, e, cfg.eval_every, task, variant));
          rows.back().demos = n;
          Say(variant + " " + task + " n=" + std::to_string(n) + " seed " + std::to_string(seed) + ": success " +
              std::to_string(static_cast<int>(100 * rows.back().success + 0.5)) + "%");
          publish();
        }
      }
    }
  }
  publish();
  if (finished_only)
    Say(std::to_string(rows.size()) + " of " + std::to_string(total) + " runs finished; the results cover those");
  return rows;
}

}  // namespace plex::experiment
