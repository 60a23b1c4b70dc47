#include "plex/training/trainer.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "datasets/sampling/embedding_cache.h"
#include "plex/core/config.h"
#include "plex/core/csv.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/core/hash.h"
#include "plex/core/phase_timer.h"
#include "plex/core/progress.h"
#include "plex/distributed/group.h"
#include "plex/models/freezing.h"
#include "plex/models/image_encoder.h"
#include "plex/models/plex_model.h"
#include "plex/models/registry.h"
#include "plex/report/plot.h"
#include "plex/report/stats.h"

namespace plex::training {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

std::string FileHash(const std::string& path) { return HashFileFnv1a64(path); }

namespace {

std::vector<std::string> DatasetFiles(const std::string& path) {
  std::vector<std::string> files;
  if (fs::is_directory(path)) {
    for (const auto& e : fs::directory_iterator(path))
      if (e.is_regular_file() && e.path().extension() == ".hdf5") files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
  } else {
    files.push_back(path);
  }
  return files;
}

// The crop randomizers own generators; with the default generator (dropout) they are all the
// randomness of a training step.
std::vector<torch::Generator*> CropGenerators(models::PolicyImpl& p) {
  std::vector<torch::Generator*> g;
  for (const auto& m : p.modules(/*include_self=*/false))
    if (auto* crop = dynamic_cast<models::CropRandomizerImpl*>(m.get())) g.push_back(&crop->generator());
  return g;
}

// Training mode, except BatchNorm layers whose parameters are frozen: they keep their running
// statistics (a frozen ResNet-18 would otherwise drift with every batch's statistics while
// requires_grad = false suggests it is fixed). Random crops stay on.
void TrainMode(models::PolicyImpl& p) {
  p.train();
  for (const auto& m : p.modules(/*include_self=*/false)) {
    auto* bn = dynamic_cast<torch::nn::BatchNorm2dImpl*>(m.get());
    if (bn && bn->weight.defined() && !bn->weight.requires_grad()) bn->eval();
  }
}

// Diagnostics as JSON (an undefined R^2 is null: JSON has no NaN) and back.
json DiagnosticsJson(const std::map<std::string, double>& d) {
  json j = json::object();
  for (const auto& [k, v] : d) j[k] = std::isfinite(v) ? json(v) : json(nullptr);
  return j;
}
std::map<std::string, double> Diagnostics(const json& j) {
  std::map<std::string, double> d;
  for (const auto& [k, v] : j.items()) d[k] = v.is_number() ? v.get<double>() : NAN;
  return d;
}

// Rank r > 0 of a data-parallel run draws its own dropout and crops: a stream derived from the
// one-process seed, the rank and the step it starts at (a resumed run's ranks > 0 start afresh
// from there; rank 0 continues the saved one).
uint64_t RankSeed(uint64_t seed, int rank, int64_t step) {
  return SplitMix64(SplitMix64(seed ^ SplitMix64(static_cast<uint64_t>(rank))) ^ static_cast<uint64_t>(step));
}

void SeedRankStreams(models::PolicyImpl& p, uint64_t dropout_seed, int rank, int64_t step) {
  torch::manual_seed(RankSeed(dropout_seed, rank, step));
  for (auto* g : CropGenerators(p)) g->set_current_seed(RankSeed(g->current_seed(), rank, step));
}

bool EncoderFrozen(models::PlexModelImpl& m) {
  for (const auto& p : m.obs_encoder->parameters())
    if (p.requires_grad()) return false;
  return true;
}

// The data against the model before the first step: a mismatch found in forward() would be
// a LibTorch error deep in a module, naming neither the dataset nor the key.
void CheckDataFitsModel(const datasets::WindowSampler& sampler, const RunConfig& cfg, const std::string& where) {
  const auto& m = cfg.model;
  const auto& first = *sampler.stores().at(0);
  const std::string data = "data.datasets[0] (" + first.config().path + ")";
  if (sampler.action_dim() > 0 && sampler.action_dim() != m.action_dim)
    throw UserError(where + ": " + data + ": actions have " + std::to_string(sampler.action_dim()) +
                    " dims, but model.action_dim is " + std::to_string(m.action_dim));
  if (m.obs.kind == "image") {
    const auto& img = m.obs.image;
    if (first.height() != img.image_size || first.width() != img.image_size)
      throw UserError(where + ": " + data + ": images are " + std::to_string(first.height()) + "x" +
                      std::to_string(first.width()) + ", but model.obs.image.image_size is " +
                      std::to_string(img.image_size));
    for (const auto& cam : img.cameras)
      if (std::find(first.cameras().begin(), first.cameras().end(), cam) == first.cameras().end()) {
        std::string have;
        for (const auto& c : first.cameras()) have += (have.empty() ? "" : ", ") + c;
        throw UserError(where + ": model.obs.image.cameras names '" + cam + "', but " + data + " has cameras [" + have +
                        "] (data's image_keys / camera_names)");
      }
  }
  if (m.proprio_dim > 0 && sampler.proprio_dim() > 0 && sampler.proprio_dim() != m.proprio_dim)
    throw UserError(where + ": " + data + ": proprio has " + std::to_string(sampler.proprio_dim()) +
                    " dims, but model.proprio_dim is " + std::to_string(m.proprio_dim));
}

}  // namespace

struct Trainer::State {
  RunConfig cfg;
  std::string dir;
  TrainerOptions opt;
  torch::Device device{torch::kCPU};
  models::Policy policy;
  std::shared_ptr<datasets::WindowSampler> sampler;
  std::vector<torch::Tensor> params;
  std::unique_ptr<torch::optim::AdamW> optim;
  models::LossWeights weights;
  std::shared_ptr<distributed::Group> group;  // null: one process
  int rank = 0, world = 1;
  bool lead() const { return rank == 0; }  // the one rank that writes

  // progress, restored on resume
  int64_t step = 0;
  int iteration = 0;
  int best_iteration = 0;
  double best_value = NAN;
  json rows = json::array();
  std::vector<IterationReport> reports;

  std::string Ckpt(const std::string& name) const { return (fs::path(dir) / "checkpoints" / name).string(); }
  int64_t total_steps() const { return int64_t(cfg.train.iterations) * cfg.train.steps_per_iteration; }

  void Setup();
  void PrepareRunDirectory();
  void WriteRunRecord() const;
  void Resume();
  void ResumeProgress(const json& trainer_json, const std::string& file);
  double Lr(int64_t s) const {
    const int w = cfg.train.warmup_steps;
    return w > 0 ? cfg.train.lr * std::min(1.0, double(s + 1) / w) : cfg.train.lr;
  }
  models::Batch Prepare(const datasets::SampledBatch& sb, models::LossWeights* w) const;
  datasets::Shard shard() const { return {rank, world}; }
  // Several processes: the loss this rank backpropagates, its share of the global batch loss
  // (terms weighted by their positions over the positions of all ranks); `shares` gets its
  // share of each term and of the total, which summed over ranks are the batch's values. One
  // process: the model's total as it is, and its terms' values.
  torch::Tensor ShardLoss(const models::PolicyOutput& out, const models::LossWeights& w,
                          std::map<std::string, double>* shares) const;
  // `shares` summed over ranks: the batch's terms (those any rank has) and total as one
  // process reports them. `extra` values, when given, are summed in the same collective.
  std::map<std::string, double> SumShares(const std::map<std::string, double>& shares,
                                          std::vector<double>* extra = nullptr) const;
  // Gradients summed over ranks (a parameter that got none anywhere keeps none); returns
  // SumShares(shares).
  std::map<std::string, double> ReduceGradients(const std::map<std::string, double>& shares);
  void Barrier() const {
    if (group) group->Barrier();
  }
  // mean validation losses; `diagnostics` gets IterationReport::diagnostics
  std::map<std::string, double> Validate(std::map<std::string, double>* diagnostics);
  void SaveLatest() const;
  void WriteMetrics() const;
};

Trainer::Trainer(RunConfig config, std::string run_dir, TrainerOptions options) : s_(std::make_unique<State>()) {
  s_->cfg = std::move(config);
  fs::path d(run_dir);
  if (!d.has_filename()) d = d.parent_path();  // "runs/ex/" -> "runs/ex"
  s_->dir = d.string();
  s_->opt = std::move(options);
  s_->Setup();
}

Trainer::~Trainer() = default;

models::PolicyImpl& Trainer::policy() { return *s_->policy; }

void Trainer::State::Setup() {
  const auto& t = cfg.train;
  cfg.Validate(dir + "/config.yaml");
  group = opt.group;
  if (group) {
    rank = group->rank();
    world = group->size();
    opt.progress = opt.progress && lead();
    if (cfg.data.batch_size % world != 0)
      throw UserError(dir + "/config.yaml: key 'data.batch_size': " + std::to_string(cfg.data.batch_size) +
                      " is the global batch and must be a multiple of the " + std::to_string(world) +
                      " processes (WORLD_SIZE)");
  }
  if (lead()) PrepareRunDirectory();
  Barrier();
  // train.threads and the allocator are process-wide settings: the program applies them before
  // it builds a trainer (plex::ConfigureProcess, plex/models/process.h); run.json records the
  // thread count the run actually had.
  device = torch::Device(t.device);
  // one GPU per process: "cuda" means the rank's own (LOCAL_RANK)
  if (group && device.is_cuda() && !device.has_index())
    device = torch::Device(torch::kCUDA, static_cast<c10::DeviceIndex>(group->local_rank()));
  if (device.is_cuda() && !torch::cuda::is_available())
    throw UserError("train.device: '" + t.device + "' asked for, but this LibTorch has no usable CUDA device");
  weights = models::StageLossWeights(t.stage);

  // the policy: init from the config, optionally the weights of an earlier stage, the stage's tune
  policy = models::MakePolicy(cfg.model);
  if (!t.init.empty()) {
    std::error_code ec;
    if (!fs::is_directory(t.init, ec))
      throw UserError("key 'train.init': " + t.init + ": no such checkpoint directory");
    const auto init_cfg = checkpoint::LoadCheckpointConfig(t.init);
    if (ToYaml(init_cfg.obs) != ToYaml(cfg.model.obs) || init_cfg.hidden != cfg.model.hidden)
      throw UserError("train.init: " + t.init + ": its model config differs from model: (obs encoder or hidden size)");
    checkpoint::LoadWeightsInto(*policy, t.init);
  }
  policy->ApplyTune(t.tune);
  policy->to(device);
  params = models::TrainableParameters(*policy);
  if (params.empty()) throw UserError(dir + ": train.tune leaves no trainable parameters");
  // The dropout stream: torch's default generator, seeded here from train.seed whatever
  // MakePolicy or anything before it drew (the crops draw from their own generators).
  torch::manual_seed(t.seed);
  if (rank > 0) SeedRankStreams(*policy, t.seed, rank, 0);

  // data; the embedding cache when the encoder is frozen
  sampler = datasets::WindowSampler::FromConfig(cfg.data);
  if (cfg.model.condition_on_returns) sampler->FillReturns();  // returns-to-go from the rewards
  CheckDataFitsModel(*sampler, cfg, dir + "/config.yaml");
  bool has_action_data = false;
  for (const auto& dc : cfg.data.datasets) has_action_data = has_action_data || dc.modality != "video";
  if ((t.stage == "ex" || t.stage == "bc") && !has_action_data)
    throw UserError("train.stage " + t.stage + " trains on actions, but every dataset of data.datasets is video-only");
  auto* plex = dynamic_cast<models::PlexModelImpl*>(policy.get());
  bool cache = false;
  if (t.embedding_cache != "off" && plex && cfg.model.obs.kind == "image") {
    const bool frozen = EncoderFrozen(*plex);
    if (t.embedding_cache == "on" && !frozen)
      throw UserError("train.embedding_cache: on needs a frozen image encoder (train.tune.image_encoder: none)");
    cache = frozen;
  } else if (t.embedding_cache == "on") {
    throw UserError("train.embedding_cache: on needs a PLEX model with image observations");
  }
  if (cache) {
    if (!lead()) Barrier();  // rank 0 builds what is missing, the others then load it
    const std::string cache_dir = t.cache_dir.empty() ? (fs::path(dir).parent_path() / "cache").string() : t.cache_dir;
    std::vector<std::shared_ptr<const datasets::EmbeddingTable>> tables;
    for (const auto& st : sampler->stores()) {
      bool built = false;
      tables.push_back(datasets::LoadOrBuildEmbeddings(plex->obs_encoder, *st, cache_dir, 64, &built));
      if (opt.progress)
        std::printf("[%s] embedding cache %s: %s\n", t.stage.c_str(), built ? "built" : "loaded",
                    tables.back()->path.c_str());
    }
    sampler->UseEmbeddings(std::move(tables));
    if (lead()) Barrier();
  }

  optim = std::make_unique<torch::optim::AdamW>(params, torch::optim::AdamWOptions(t.lr).weight_decay(t.weight_decay));
  if (lead()) fs::create_directories(fs::path(dir) / "checkpoints");
  if (opt.resume) Resume();
  if (group) {
    // every rank starts from rank 0's weights (the same init, unless a machine computes it
    // differently), then from the same step
    std::vector<torch::Tensor> state = policy->parameters();
    for (const auto& b : policy->buffers()) state.push_back(b);
    group->Broadcast(state, 0);
  }
  if (lead()) {
    WriteFileAtomic((fs::path(dir) / "config.yaml").string(), ToYaml(cfg));
    WriteRunRecord();
  }
}

// A new run never mixes with an old one: a non-empty run directory needs --resume (continue
// it) or --overwrite (remove the earlier run's outputs first). What killed writes left behind
// is repaired before anything is read.
void Trainer::State::PrepareRunDirectory() {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw UserError(dir + ": the run directory is a file; give a directory path");
  if (!fs::is_directory(dir, ec) || fs::is_empty(dir, ec)) return;
  if (opt.overwrite) {
    for (const char* name :
         {"checkpoints", "config.yaml", "run.json", "metrics.csv", "metrics.json", "loss.png", "diagnostics.json"})
      fs::remove_all(fs::path(dir) / name, ec);
    return;
  }
  if (!opt.resume)
    throw UserError(dir + ": the run directory is not empty; pass --resume to continue that run or --overwrite " +
                    "to replace it (its checkpoints and metrics are removed)");
  for (const std::string& d : {dir, Ckpt("")})
    for (const auto& line : RecoverAtomic(d))
      if (opt.progress) std::printf("[%s] %s\n", cfg.train.stage.c_str(), line.c_str());
}

void Trainer::State::WriteRunRecord() const {
  json datasets = json::array();
  for (const auto& dc : cfg.data.datasets)
    for (const auto& f : DatasetFiles(dc.path))
      datasets.push_back({{"file", f}, {"bytes", fs::file_size(f)}, {"fnv1a64", FileHash(f)}});
  const auto params = models::ReportParameters(*policy);
  const std::time_t now = std::time(nullptr);
  char when[32];
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  json j = {{"library", LibraryVersion()},
            {"command", opt.command},
            {"started", when},
            {"resumed_at_step", step},
            {"stage", cfg.train.stage},
            {"datasets", datasets},
            {"embedding_cache", sampler->uses_embeddings()},
            {"trainable_parameters", params.trainable},
            {"parameters", params.total},
            {"torch_threads", torch::get_num_threads()},
            {"device", device.str()},
            {"world_size", world},
            {"backend", group ? group->backend() : "none"}};
  WriteFileAtomic((fs::path(dir) / "run.json").string(), j.dump(2) + "\n");
}

void Trainer::State::Resume() {
  const std::string latest = Ckpt("latest");
  if (!fs::exists(fs::path(latest) / "trainer.json")) {
    if (opt.progress)
      std::printf("[%s] --resume: no checkpoint in %s, starting fresh\n", cfg.train.stage.c_str(), latest.c_str());
    return;
  }
  const std::string saved_file = (fs::path(dir) / "config.yaml").string(), saved = ReadFile(saved_file);
  bool same = saved == ToYaml(cfg);
  if (!same) {  // written by an earlier version (a key added since): the same config read back?
    try {
      same = ToYaml(ParseRunConfig(saved, saved_file)) == ToYaml(cfg);
    } catch (const UserError&) {}
  }
  if (!same)
    throw UserError(dir +
                    "/config.yaml: --resume with a different config; resume with the same config and --set values");
  for (const char* name : {"optimizer.pt", "rng.pt", "trainer.json"}) checkpoint::VerifyCheckpointFile(latest, name);
  checkpoint::LoadWeightsInto(*policy, latest);
  const std::string optim_file = (fs::path(latest) / "optimizer.pt").string();
  const std::string rng_file = (fs::path(latest) / "rng.pt").string();
  try {
    torch::load(*optim, optim_file);
  } catch (const c10::Error& e) {
    throw UserError(optim_file + ": cannot restore the optimizer state: " + e.what_without_backtrace());
  }
  try {
    torch::serialize::InputArchive rng;
    rng.load_from(rng_file);
    torch::Tensor state;
    rng.read("default", state);
    at::Generator dropout_gen = torch::globalContext().defaultGenerator(torch::kCPU);  // a handle: shares the state
    dropout_gen.set_state(state);
    auto crops = CropGenerators(*policy);
    for (size_t i = 0; i < crops.size(); ++i) {
      rng.read("crop" + std::to_string(i), state);
      crops[i]->set_state(state);
    }
    // the saved streams are rank 0's; the other ranks derive theirs (after the progress below)
  } catch (const c10::Error& e) {
    throw UserError(rng_file + ": cannot restore the generator states: " + e.what_without_backtrace());
  }
  const std::string trainer_file = (fs::path(latest) / "trainer.json").string();
  try {
    ResumeProgress(json::parse(ReadFile(trainer_file)), trainer_file);
  } catch (const json::exception& e) {
    throw UserError(trainer_file + ": " + e.what());
  }
  if (rank > 0) SeedRankStreams(*policy, cfg.train.seed, rank, step);
  if (opt.progress)
    std::printf("[%s] resumed from %s at step %lld (iteration %d)\n", cfg.train.stage.c_str(), latest.c_str(),
                static_cast<long long>(step), iteration);
}

void Trainer::State::ResumeProgress(const json& j, const std::string& file) {
  step = j.at("step").get<int64_t>();
  iteration = j.at("iteration").get<int>();
  // a step outside the run (an edited file) would train with a wrong learning rate or never end
  if (step < 0 || step > total_steps() || iteration < 0 || iteration > cfg.train.iterations ||
      step != int64_t(iteration) * cfg.train.steps_per_iteration)
    throw UserError(file + ": step " + std::to_string(step) + " at iteration " + std::to_string(iteration) +
                    " does not fit this run (" + std::to_string(cfg.train.iterations) + " iterations of " +
                    std::to_string(cfg.train.steps_per_iteration) + " steps)");
  best_iteration = j.at("best_iteration").get<int>();
  best_value = j.at("best_value").is_number() ? j.at("best_value").get<double>() : NAN;
  rows = j.at("rows");
  for (const auto& r : j.at("reports")) {
    IterationReport rep;
    rep.iteration = r.at("iteration");
    rep.step = r.at("step");
    rep.train_loss = r.at("train_loss");
    rep.valid_loss = r.at("valid_loss").is_number() ? r.at("valid_loss").get<double>() : NAN;
    rep.valid_terms = r.at("valid_terms").get<std::map<std::string, double>>();
    if (r.contains("diagnostics")) rep.diagnostics = Diagnostics(r.at("diagnostics"));
    rep.checkpoint = r.at("checkpoint");
    if (r.at("score").is_number()) rep.score = r.at("score").get<double>();
    reports.push_back(rep);
  }
}

models::Batch Trainer::State::Prepare(const datasets::SampledBatch& sb, models::LossWeights* w) const {
  models::Batch b = sb.batch.to(device);
  *w = weights;
  if (sb.has_actions.defined()) {
    const double real = sb.has_actions.sum().item<double>();
    if (real == 0) {
      w->grounded = w->predicted = 0;  // video-only batch: no executor pass at all
      w->action = 0;
    } else if (real < sb.has_actions.size(0)) {
      b.action_valid = sb.has_actions.to(device);
    }
  }
  if (!b.actions.defined() && cfg.model.action_dim > 0 && (w->grounded != 0 || w->predicted != 0 || w->action != 0))
    throw UserError("data: the batch has no actions but stage '" + cfg.train.stage + "' needs them");
  return b;
}

// The global batch mean of term t is sum_r n_rt * mean_rt / sum_r n_rt (n: the positions each
// rank's masked mean divided by), so rank r backpropagates sum_t w_t * n_rt / N_t * mean_rt and
// the gradients summed over ranks are the one-process gradients. The position counts are
// summed before the backward pass; a term without a count is averaged over the ranks that
// have it.
torch::Tensor Trainer::State::ShardLoss(const models::PolicyOutput& out, const models::LossWeights& w,
                                        std::map<std::string, double>* shares) const {
  const auto& total = out.losses.at("total");
  shares->clear();
  if (!group) {
    for (const auto& [k, v] : out.losses) (*shares)[k] = v.item<double>();
    return total;
  }
  const auto& names = models::LossTermNames();
  const int64_t n = static_cast<int64_t>(names.size());
  std::vector<double> local(n, 0.0);
  for (int64_t i = 0; i < n; ++i) {
    if (!out.losses.count(names[i])) continue;
    auto c = out.loss_counts.find(names[i]);
    local[i] = c != out.loss_counts.end() ? c->second.item<double>() : 1.0;
  }
  const auto all = group->SumValues(local);
  torch::Tensor share = torch::zeros({}, total.options());
  for (int64_t i = 0; i < n; ++i) {
    auto it = out.losses.find(names[i]);
    if (it == out.losses.end()) continue;
    const double N = all[i];
    const double k = N > 0 ? local[i] / N : 0.0;
    share = share + (w.Of(names[i]) * k) * it->second;
    (*shares)[names[i]] = k * it->second.item<double>();
  }
  (*shares)["total"] = share.item<double>();
  return share;
}

std::map<std::string, double> Trainer::State::SumShares(const std::map<std::string, double>& shares,
                                                        std::vector<double>* extra) const {
  const auto& names = models::LossTermNames();
  const size_t n = names.size(), e = extra ? extra->size() : 0;
  // [extra..., present x n, share x n, total share]
  std::vector<double> v(extra ? *extra : std::vector<double>{});
  v.resize(e + 2 * n + 1, 0.0);
  for (size_t i = 0; i < n; ++i)
    if (auto it = shares.find(names[i]); it != shares.end()) {
      v[e + i] = 1.0;
      v[e + n + i] = it->second;
    }
  v[e + 2 * n] = shares.at("total");
  v = group->SumValues(v);
  if (extra) extra->assign(v.begin(), v.begin() + e);
  std::map<std::string, double> global;
  for (size_t i = 0; i < n; ++i)
    if (v[e + i] > 0) global[names[i]] = v[e + n + i];
  global["total"] = v[e + 2 * n];
  return global;
}

std::map<std::string, double> Trainer::State::ReduceGradients(const std::map<std::string, double>& shares) {
  // which parameters got a gradient, summed with the losses in one collective
  std::vector<double> has(params.size());
  for (size_t i = 0; i < params.size(); ++i) has[i] = params[i].grad().defined() ? 1.0 : 0.0;
  auto global = SumShares(shares, &has);
  std::vector<torch::Tensor> grads;
  for (size_t i = 0; i < params.size(); ++i) {
    if (has[i] == 0) continue;  // no rank computed it: the optimiser skips it, as in one process
    if (!params[i].grad().defined()) params[i].mutable_grad() = torch::zeros_like(params[i]);
    grads.push_back(params[i].grad());
  }
  group->AllReduceSum(grads);
  return global;
}

namespace {

// Adds the steps of `pred` / `target` [B,K,D] where `mask` [B,K] is set to `fit`.
void AddMasked(const torch::Tensor& pred, const torch::Tensor& target, const torch::Tensor& mask,
               stats::RegressionFit* fit) {
  const auto p = pred.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  const auto y = target.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  const auto m = mask.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  const int64_t D = p.size(-1), steps = m.numel();
  const float *pp = p.data_ptr<float>(), *yp = y.data_ptr<float>(), *mp = m.data_ptr<float>();
  for (int64_t i = 0; i < steps; ++i)
    if (mp[i] > 0.5f) fit->Add(pp + i * D, yp + i * D, static_cast<int>(D));
}

// The action path a diagnostic reads: the grounded one (EX's inverse dynamics) when it ran.
const torch::Tensor* ActionOutput(const models::PolicyOutput& out) {
  for (const char* k : {"actions_grounded_path", "actions_predicted_path", "actions"}) {
    auto it = out.outputs.find(k);
    if (it != out.outputs.end()) return &it->second;
  }
  return nullptr;
}

}  // namespace

std::map<std::string, double> Trainer::State::Validate(std::map<std::string, double>* diagnostics) {
  using torch::indexing::Slice;
  std::map<std::string, double> sums;
  diagnostics->clear();
  bool any = false;
  for (size_t d = 0; d < cfg.data.datasets.size(); ++d)
    any = any || !sampler->Indices(datasets::Split::kValid, d).empty();
  if (cfg.train.valid_batches == 0 || !any) return sums;
  policy->eval();
  torch::NoGradGuard no_grad;
  std::map<std::string, int> counts;
  stats::RegressionFit actions(cfg.model.action_dim), future(cfg.model.hidden), copy(cfg.model.hidden);
  for (int i = 0; i < cfg.train.valid_batches; ++i) {
    models::LossWeights w;
    auto b = Prepare(sampler->Sample(datasets::Split::kValid, i, shard()), &w);
    auto out = policy->Forward(b, w);
    std::map<std::string, double> terms;  // this validation batch's, over every rank's shard
    ShardLoss(out, w, &terms);
    if (group) terms = SumShares(terms);
    for (const auto& [k, v] : terms) {
      sums[k] += v;
      counts[k] += 1;
    }
    const torch::Tensor* act = ActionOutput(out);
    if (act && b.actions.defined() && act->size(-1) == cfg.model.action_dim) {
      const auto now = Slice(0, act->size(1));  // the steps the actions were read at
      AddMasked(*act, b.actions.index({Slice(), now}), b.ActionLossMask().index({Slice(), now}), &actions);
    }
    auto pred = out.outputs.find("pred_obs_emb_sg"), target = out.outputs.find("target_obs_emb"),
         current = out.outputs.find("current_obs_emb");
    if (pred != out.outputs.end() && target != out.outputs.end() && current != out.outputs.end() &&
        pred->second.size(-1) == cfg.model.hidden) {
      const auto m = b.mask.index({Slice(), Slice(0, pred->second.size(1))});
      AddMasked(pred->second, target->second, m, &future);
      AddMasked(current->second, target->second, m, &copy);
    }
  }
  for (auto& [k, v] : sums) v /= counts[k];
  if (group) {  // the fits of every rank's shards
    std::vector<stats::RegressionFit*> fits{&actions, &future, &copy};
    std::vector<double> m;
    for (auto* f : fits) {
      const auto fm = f->Moments();
      m.insert(m.end(), fm.begin(), fm.end());
    }
    m = group->SumValues(m);
    auto at = m.begin();
    for (auto* f : fits) {
      const auto len = static_cast<std::ptrdiff_t>(f->Moments().size());
      f->SetMoments(std::vector<double>(at, at + len));
      at += len;
    }
  }
  auto& diag = *diagnostics;
  if (actions.count() > 1) {
    diag["action_mse"] = actions.mse();
    diag["action_const_mse"] = actions.constant_mse();
    diag["action_r2"] = actions.mean_r2();
    const auto r2 = actions.r2();
    for (size_t d = 0; d < r2.size(); ++d) diag["action_r2_" + std::to_string(d)] = r2[d];
    diag["action_steps"] = static_cast<double>(actions.count());
  }
  if (future.count() > 0) {
    diag["future_mse"] = future.mse();
    diag["future_copy_mse"] = copy.mse();
    diag["future_steps"] = static_cast<double>(future.count());
  }
  TrainMode(*policy);
  return sums;
}

void Trainer::State::SaveLatest() const {
  checkpoint::CheckpointMeta meta{cfg.train.stage, iteration, step, reports.empty() ? NAN : reports.back().valid_loss,
                                  dir};
  checkpoint::SavePolicyCheckpoint(*policy, meta, Ckpt("latest"), [&](const std::string& tmp) {
    torch::save(*optim, (fs::path(tmp) / "optimizer.pt").string());
    torch::serialize::OutputArchive rng;
    rng.write("default", torch::globalContext().defaultGenerator(torch::kCPU).get_state());
    auto crops = CropGenerators(*policy);
    for (size_t i = 0; i < crops.size(); ++i) rng.write("crop" + std::to_string(i), crops[i]->get_state());
    rng.save_to((fs::path(tmp) / "rng.pt").string());
    json reps = json::array();
    for (const auto& r : reports)
      reps.push_back({{"iteration", r.iteration},
                      {"step", r.step},
                      {"train_loss", r.train_loss},
                      {"valid_loss", std::isfinite(r.valid_loss) ? json(r.valid_loss) : json(nullptr)},
                      {"valid_terms", r.valid_terms},
                      {"diagnostics", DiagnosticsJson(r.diagnostics)},
                      {"checkpoint", r.checkpoint},
                      {"score", r.score ? json(*r.score) : json(nullptr)}});
    json j = {{"step", step},
              {"iteration", iteration},
              {"best_iteration", best_iteration},
              {"best_value", std::isfinite(best_value) ? json(best_value) : json(nullptr)},
              {"rows", rows},
              {"reports", reps}};
    WriteFileAtomic((fs::path(tmp) / "trainer.json").string(), j.dump() + "\n");
  });
}

void Trainer::State::WriteMetrics() const {
  // columns: fixed ones, then every loss term seen
  std::set<std::string> terms;
  for (const auto& r : rows)
    for (const auto& [k, v] : r.items())
      if (k.rfind("loss_", 0) == 0 || k.rfind("diag_", 0) == 0) terms.insert(k);
  std::vector<std::string> cols{"step", "iteration", "split", "lr", "loss"};
  cols.insert(cols.end(), terms.begin(), terms.end());
  cols.push_back("steps_per_s");
  // the whole file again each time (columns grow as loss terms appear); a cell is empty where a
  // row lacks the column, numbers are written as the JSON rows hold them (nlohmann's shortest
  // round trip: "0.1", "1e-05", "2.0")
  CsvWriter csv(cols);
  for (const auto& r : rows) {
    std::vector<std::string> cells;
    for (const auto& c : cols) {
      if (!r.contains(c) || r[c].is_null())
        cells.emplace_back();
      else
        cells.push_back(r[c].is_string() ? r[c].get<std::string>() : r[c].dump());
    }
    csv.Row(cells);
  }
  csv.Write((fs::path(dir) / "metrics.csv").string());
  WriteFileAtomic((fs::path(dir) / "metrics.json").string(), rows.dump(1) + "\n");

  // loss curves; log scale when every loss is positive (they span decades)
  plot::Series train{"train loss", {}, {}, {}, {}}, valid{"valid loss", {}, {}, {}, {}};
  bool positive = true;
  for (const auto& r : rows) {
    if (!r.contains("loss") || !r["loss"].is_number()) continue;
    auto& ser = r["split"] == "train" ? train : valid;
    ser.x.push_back(r["step"].get<double>());
    ser.y.push_back(r["loss"].get<double>());
    positive = positive && ser.y.back() > 0;
  }
  plot::ChartOptions o;
  o.title = "[" + cfg.train.stage + "] " + dir;
  o.x_label = "step";
  o.y_label = "loss";
  o.log_y = positive;
  std::vector<plot::Series> series{train};
  if (!valid.x.empty()) series.push_back(valid);
  plot::LineChart(series, o, (fs::path(dir) / "loss.png").string());
}

TrainResult Trainer::Run() {
  State& s = *s_;
  const auto& t = s.cfg.train;
  const int64_t total = s.total_steps();
  const int64_t start_step = s.step;
  const auto t0 = Clock::now();
  const double reduce_s0 = s.group ? s.group->reduce_seconds() : 0;
  const int64_t reduce_bytes0 = s.group ? s.group->reduced_bytes() : 0;
  TrainResult result;
  auto finish = [&] {
    const double el = std::chrono::duration<double>(Clock::now() - t0).count();
    result.iterations = s.reports;
    result.best_iteration = s.best_iteration;
    result.best_checkpoint = s.best_iteration > 0 ? s.Ckpt("best") : "";
    result.latest_checkpoint = s.iteration > 0 ? s.Ckpt("latest") : "";
    result.steps_per_s = el > 0 ? (s.step - start_step) / el : 0;
    if (s.group) {
      result.world_size = s.world;
      result.allreduce_s = s.group->reduce_seconds() - reduce_s0;
      result.allreduce_bytes = s.group->reduced_bytes() - reduce_bytes0;
      s.group->Barrier();  // rank 0's last writes are done when every rank returns
    }
    return result;
  };

  while (s.iteration < t.iterations) {
    const int it = s.iteration + 1;  // 1-based for people
    // batch index = global step: a resumed run draws exactly the batches it would have
    datasets::BatchLoader loader(s.sampler, datasets::Split::kTrain, s.cfg.data.threads, s.cfg.data.prefetch,
                                 static_cast<uint64_t>(s.step), s.shard());
    TrainMode(*s.policy);
    double loss_sum = 0;
    int loss_n = 0;
    std::map<std::string, double> window;  // losses since the last log row
    int window_n = 0;
    auto t_log = Clock::now();
    int64_t log_from = s.step;
    const int64_t it_end = int64_t(it) * t.steps_per_iteration;
    while (s.step < it_end) {
      if (s.opt.stop_after_steps >= 0 && s.step >= s.opt.stop_after_steps) {
        if (s.opt.progress)
          std::printf("[%s] stopped after step %lld (as asked)\n", t.stage.c_str(), static_cast<long long>(s.step));
        return finish();
      }
      models::LossWeights w;
      models::Batch b;
      {
        ScopedPhase phase("step.data");
        b = s.Prepare(loader.Next(), &w);
      }
      const double lr = s.Lr(s.step);
      for (auto& g : s.optim->param_groups()) static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr);
      models::PolicyOutput out;
      {
        ScopedPhase phase("step.forward");
        out = s.policy->Forward(b, w);
      }
      std::map<std::string, double> losses;  // the batch's (all ranks') loss terms and total
      torch::Tensor objective;
      {
        ScopedPhase phase("step.loss_values");
        objective = s.ShardLoss(out, w, &losses);
      }
      {
        ScopedPhase phase("step.backward");
        s.optim->zero_grad();
        objective.backward();
      }
      if (s.group) {
        ScopedPhase phase("step.allreduce");
        losses = s.ReduceGradients(losses);
      }
      {
        ScopedPhase phase("step.optimizer");
        if (t.grad_clip > 0) torch::nn::utils::clip_grad_norm_(s.params, t.grad_clip);
        s.optim->step();
      }
      ++s.step;
      const double loss = losses.at("total");
      if (!std::isfinite(loss))
        throw std::runtime_error("training diverged: loss " + std::to_string(loss) + " at step " +
                                 std::to_string(s.step));
      loss_sum += loss;
      ++loss_n;
      for (const auto& [k, v] : losses) window[k] += v;
      ++window_n;
      if (s.step % t.log_every == 0 || s.step == it_end) {
        const double el = std::chrono::duration<double>(Clock::now() - t_log).count();
        const double rate = el > 0 ? (s.step - log_from) / el : 0;
        json row = {{"step", s.step},
                    {"iteration", it},
                    {"split", "train"},
                    {"lr", lr},
                    {"loss", window["total"] / window_n},
                    {"steps_per_s", rate}};
        for (const auto& [k, v] : window)
          if (k != "total") row["loss_" + k] = v / window_n;
        s.rows.push_back(row);
        if (s.opt.progress) {
          std::printf("[%s] iter %d/%d step %lld/%lld loss %.4f", t.stage.c_str(), it, t.iterations,
                      static_cast<long long>(s.step), static_cast<long long>(total), window["total"] / window_n);
          for (const auto& [k, v] : window)
            if (k != "total") std::printf(" %s %.4f", k.c_str(), v / window_n);
          std::printf(" lr %.1e | %.2f steps/s ETA %s\n", lr, rate,
                      FormatDuration(SecondsLeft(total - s.step, rate), DurationStyle::kUnits).c_str());
          std::fflush(stdout);
        }
        window.clear();
        window_n = 0;
        t_log = Clock::now();
        log_from = s.step;
      }
    }

    IterationReport rep;
    rep.iteration = it;
    rep.step = s.step;
    rep.train_loss = loss_n ? loss_sum / loss_n : NAN;
    rep.valid_terms = s.Validate(&rep.diagnostics);
    rep.valid_loss = rep.valid_terms.count("total") ? rep.valid_terms["total"] : NAN;
    if (!rep.valid_terms.empty()) {
      json row = {{"step", s.step}, {"iteration", it}, {"split", "valid"}, {"loss", rep.valid_loss}};
      for (const auto& [k, v] : rep.valid_terms)
        if (k != "total") row["loss_" + k] = v;
      const json diag = DiagnosticsJson(rep.diagnostics);  // named: items() must not outlive it
      for (const auto& [k, v] : diag.items()) row["diag_" + k] = v;
      s.rows.push_back(row);
    }
    if (!rep.diagnostics.empty() && s.lead()) {
      json d = DiagnosticsJson(rep.diagnostics);
      d["iteration"] = it;
      d["step"] = s.step;
      WriteFileAtomic((fs::path(s.dir) / "diagnostics.json").string(), d.dump(2) + "\n");
    }
    checkpoint::CheckpointMeta meta{t.stage, it, s.step, rep.valid_loss, s.dir};
    char name[32];
    std::snprintf(name, sizeof name, "iter_%03d", it);
    rep.checkpoint = t.save_iterations ? s.Ckpt(name) : s.Ckpt("latest");
    if (t.save_iterations && s.lead()) checkpoint::SavePolicyCheckpoint(*s.policy, meta, rep.checkpoint);
    if (s.opt.on_iteration) {
      s.Barrier();  // the iteration's checkpoint is on disk for every rank's callback
      s.policy->eval();
      rep.score = s.opt.on_iteration(rep, s.policy);
      TrainMode(*s.policy);
      if (s.group) {  // rank 0's score decides "best" everywhere
        const auto v = s.group->BroadcastValues({rep.score ? 1.0 : 0.0, rep.score.value_or(0.0)}, 0);
        rep.score = v[0] > 0 ? std::optional<double>(v[1]) : std::nullopt;
      }
    }
    // best: the highest score when a callback scores iterations (iterations it skips are not
    // candidates), else the lowest validation loss (the training loss without validation)
    const bool candidate = rep.score.has_value() || !s.opt.on_iteration;
    const double value = rep.score ? *rep.score : (std::isfinite(rep.valid_loss) ? -rep.valid_loss : -rep.train_loss);
    if (candidate && (s.best_iteration == 0 || value > s.best_value)) {
      s.best_value = value;
      s.best_iteration = it;
      if (s.lead()) checkpoint::SavePolicyCheckpoint(*s.policy, meta, s.Ckpt("best"));
    }
    s.reports.push_back(rep);
    s.iteration = it;
    if (s.lead()) {
      s.SaveLatest();
      s.WriteMetrics();
    }
    if (s.opt.progress) {
      std::printf("[%s] iteration %d/%d: train loss %.4f", t.stage.c_str(), it, t.iterations, rep.train_loss);
      if (std::isfinite(rep.valid_loss)) std::printf(", valid loss %.4f", rep.valid_loss);
      if (rep.score) std::printf(", score %.3f", *rep.score);
      const auto& d = rep.diagnostics;
      if (d.count("action_r2"))
        std::printf(", action MSE %.4f (constant %.4f, R2 %.3f)", d.at("action_mse"), d.at("action_const_mse"),
                    d.at("action_r2"));
      if (d.count("future_mse"))
        std::printf(", future MSE %.3g (copy %.3g)", d.at("future_mse"), d.at("future_copy_mse"));
      std::printf("%s\n", s.best_iteration == it ? " (best)" : "");
      std::fflush(stdout);
    }
  }
  return finish();
}

}  // namespace plex::training
