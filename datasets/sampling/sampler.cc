#include "datasets/sampling/sampler.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "datasets/io/returns.h"
#include "datasets/sampling/embedding_cache.h"
#include "datasets/sampling/pixels.h"
#include "envs/core/rng.h"
#include "plex/core/error.h"
#include "plex/core/hash.h"
#include "plex/core/phase_timer.h"

namespace plex::datasets {
namespace {

int64_t Below(plex::envs::Rng& rng, int64_t n) {  // uniform in [0, n)
  return std::min<int64_t>(n - 1, static_cast<int64_t>(rng.Uniform() * static_cast<double>(n)));
}

// torch::zeros fills large tensors with at::parallel_for, which on a loader thread starts its
// own OpenMP team (the thread count setting is per thread) and oversubscribes the cores; a
// plain memset does not.
torch::Tensor Zeros(torch::IntArrayRef shape, torch::ScalarType dtype) {
  torch::Tensor t = torch::empty(shape, dtype);
  std::memset(t.data_ptr(), 0, t.numel() * t.element_size());
  return t;
}

}  // namespace

WindowSampler::WindowSampler(SamplerConfig config, std::vector<std::shared_ptr<const TrajectoryStore>> stores)
    : config_(std::move(config)), stores_(std::move(stores)) {
  config_.Validate("data");
  if (stores_.empty()) throw plex::UserError("data: no datasets");
  for (size_t d = 0; d < stores_.size(); ++d) {
    const auto& s = *stores_[d];
    const std::string where = "data: datasets[" + std::to_string(d) + "] (" + s.config().path + ")";
    if (d == 0) {
      cameras_ = s.cameras();
      H_ = s.height();
      W_ = s.width();
    } else if (s.cameras() != cameras_ || s.height() != H_ || s.width() != W_) {
      throw plex::UserError(where + ": cameras/image size differ from datasets[0]");
    }
    const bool video = s.config().modality == "video";
    if (!video && s.action_dim() == 0)
      throw plex::UserError(where + ": modality " + s.config().modality + " needs actions");
    if (s.proprio_dim() > 0 && !video) {
      if (proprio_dim_ && proprio_dim_ != s.proprio_dim()) throw plex::UserError(where + ": proprio size differs");
      proprio_dim_ = s.proprio_dim();
    }
    if (s.action_dim() > 0 && !video) {
      if (action_dim_ && action_dim_ != s.action_dim()) throw plex::UserError(where + ": action size differs");
      action_dim_ = s.action_dim();
    }
  }
  BuildPools();
}

std::shared_ptr<WindowSampler> WindowSampler::FromConfig(const SamplerConfig& config) {
  std::vector<std::shared_ptr<const TrajectoryStore>> stores;
  for (const auto& d : config.datasets) stores.push_back(TrajectoryStore::Load(d));
  return std::make_shared<WindowSampler>(config, std::move(stores));
}

void WindowSampler::BuildPools() {
  train_.assign(stores_.size(), {});
  valid_.assign(stores_.size(), {});
  for (size_t d = 0; d < stores_.size(); ++d) {
    const auto& s = *stores_[d];
    const DatasetConfig& dc = s.config();
    std::map<std::string, std::vector<int>> by_task;
    for (size_t i = 0; i < s.size(); ++i) by_task[s.traj(i).task].push_back(static_cast<int>(i));
    std::vector<int> train, valid;
    for (auto& [task, idx] : by_task) {
      std::vector<int> t, v;
      if (dc.split == "train") {
        t = idx;
      } else if (dc.split == "valid") {
        v = idx;
      } else if (dc.split == "file") {
        for (int i : idx) {
          if (s.traj(i).file_train) t.push_back(i);
          if (s.traj(i).file_valid) v.push_back(i);
        }
      } else {
        // a fixed-seed shuffle per task: the split does not depend on the other tasks
        plex::envs::Rng rng(SplitMix64(config_.seed) ^ SeedHash(task));
        std::vector<int> order = idx;
        for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[Below(rng, static_cast<int64_t>(i))]);
        const size_t n = order.size();
        size_t nv = static_cast<size_t>(config_.valid_fraction * n + 0.5);
        if (config_.valid_fraction > 0 && n >= 2) nv = std::max<size_t>(nv, 1);
        nv = std::min(nv, n > 0 ? n - 1 : 0);
        v.assign(order.begin(), order.begin() + nv);
        t.assign(order.begin() + nv, order.end());
      }
      if (dc.max_per_task > 0 && static_cast<int>(t.size()) > dc.max_per_task) t.resize(dc.max_per_task);
      train.insert(train.end(), t.begin(), t.end());
      valid.insert(valid.end(), v.begin(), v.end());
    }
    for (auto* p : {&train, &valid}) std::sort(p->begin(), p->end());
    auto fill = [&](Pool* pool, const std::vector<int>& ids) {
      pool->trajs = ids;
      int64_t c = 0;
      for (int i : ids) {
        c += s.traj(i).length;
        pool->cum.push_back(c);
        pool->by_task[s.traj(i).task].push_back(i);
      }
    };
    fill(&train_[d], train);
    fill(&valid_[d], valid);
  }
}

const std::vector<int>& WindowSampler::Indices(Split split, int dataset) const {
  return (split == Split::kTrain ? train_ : valid_).at(dataset).trajs;
}

std::vector<WindowRef> WindowSampler::Draw(Split split, uint64_t batch_index) const {
  const auto& pools = split == Split::kTrain ? train_ : valid_;
  std::vector<double> cum_w;
  double w = 0;
  for (size_t d = 0; d < pools.size(); ++d) {
    if (!pools[d].trajs.empty() && pools[d].cum.back() > 0) w += stores_[d]->config().weight;
    cum_w.push_back(w);
  }
  if (w <= 0)
    throw plex::UserError(std::string("data: the ") + (split == Split::kTrain ? "training" : "validation") +
                          " split is empty (valid_fraction " + std::to_string(config_.valid_fraction) + ")");
  plex::envs::Rng rng(SplitMix64(SplitMix64(config_.seed) ^ (split == Split::kTrain ? 0x7121ull : 0x7A11Dull)) ^
                      SplitMix64(batch_index + 1));
  std::vector<WindowRef> out(config_.batch_size);
  const std::string& style = config_.goal_style;
  for (auto& r : out) {
    const double u = rng.Uniform() * w;
    r.dataset = static_cast<int>(std::upper_bound(cum_w.begin(), cum_w.end(), u) - cum_w.begin());
    r.dataset = std::min<int>(r.dataset, static_cast<int>(pools.size()) - 1);
    while (pools[r.dataset].trajs.empty()) --r.dataset;  // u landed on an empty pool's zero-width slot
    const Pool& p = pools[r.dataset];
    const auto& s = *stores_[r.dataset];
    const double v = rng.Uniform() * static_cast<double>(p.cum.back());
    const size_t k = std::min(
        p.trajs.size() - 1,
        static_cast<size_t>(std::upper_bound(p.cum.begin(), p.cum.end(), static_cast<int64_t>(v)) - p.cum.begin()));
    r.traj = p.trajs[k];
    const StoredTrajectory& t = s.traj(r.traj);
    r.end = Below(rng, t.length);
    if (style == "blank" || s.config().modality == "visuomotor") continue;
    int g = r.traj;
    if (config_.goal_source == "other") {
      const auto& same_task = p.by_task.at(t.task);
      if (same_task.size() > 1) {
        const int64_t j = Below(rng, static_cast<int64_t>(same_task.size()) - 1);
        g = same_task[j] >= r.traj ? same_task[j + 1] : same_task[j];  // skip the window's own
      }
    }
    const StoredTrajectory& gt = s.traj(g);
    const int64_t last = gt.length - 1;
    int64_t step = last;
    if (style == "first-success") {
      if (!gt.success_steps.empty()) step = gt.success_steps.front();
    } else if (style == "random-success") {
      if (!gt.success_steps.empty()) step = gt.success_steps[Below(rng, static_cast<int64_t>(gt.success_steps.size()))];
    } else if (style == "random-next") {
      const int64_t from = std::min(r.end, last);
      step = std::min(last, from + 1 + Below(rng, config_.goal_n));
    } else if (style == "random-last") {
      const int64_t n = std::min<int64_t>(config_.goal_n, gt.length);
      step = gt.length - n + Below(rng, n);
    }
    r.goal_traj = g;
    r.goal_step = step;
  }
  return out;
}

void WindowSampler::FillReturns() {
  // one set over every dataset: the tail's reward bounds are the loaded data's (the reference's)
  std::vector<RewardTrace> traces;
  for (const auto& s : stores_)
    for (size_t i = 0; i < s->size(); ++i) {
      const StoredTrajectory& t = s->traj(i);
      RewardTrace r;
      r.name = "data: dataset '" + s->config().path + "': " + t.source + ": " + t.name;
      r.rewards = t.rewards;
      if (t.has_success_flags) {
        r.successes.assign(static_cast<size_t>(t.length), 0);
        for (int64_t k : t.success_steps) r.successes[k] = 1;
      }
      traces.push_back(std::move(r));
    }
  std::vector<std::vector<double>> all;
  try {
    all = datasets::ReturnsToGo(traces, config_.reward_type, config_.return_discount);
  } catch (const plex::UserError& e) {
    throw plex::UserError(std::string(e.what()) + "; condition_on_returns needs returns-to-go (data.reward_type " +
                          config_.reward_type + ", data.return_discount " + std::to_string(config_.return_discount) +
                          ")");
  }
  returns_.assign(stores_.size(), {});
  size_t k = 0;
  for (size_t d = 0; d < stores_.size(); ++d)
    for (size_t i = 0; i < stores_[d]->size(); ++i) returns_[d].push_back(std::move(all[k++]));
  fill_returns_ = true;
}

const std::vector<double>& WindowSampler::ReturnsToGo(int dataset, int traj) const {
  static const std::vector<double> kNone;
  if (!fill_returns_) return kNone;
  return returns_.at(dataset).at(traj);
}

void WindowSampler::UseEmbeddings(std::vector<std::shared_ptr<const EmbeddingTable>> tables) {
  if (tables.size() != stores_.size())
    throw plex::UserError("data: " + std::to_string(tables.size()) + " embedding tables for " +
                          std::to_string(stores_.size()) + " datasets");
  for (size_t d = 0; d < tables.size(); ++d) {
    if (!tables[d] || tables[d]->traj.size() != stores_[d]->size())
      throw plex::UserError("data: embedding table " + std::to_string(d) + " does not match dataset '" +
                            stores_[d]->config().path + "'");
    if (tables[d]->dim != tables[0]->dim) throw plex::UserError("data: embedding tables disagree on the feature size");
  }
  tables_ = std::move(tables);
}

SampledBatch WindowSampler::Assemble(const std::vector<WindowRef>& windows) const {
  const int64_t B = static_cast<int64_t>(windows.size()), T = config_.window();
  const int64_t H = H_, W = W_, fb = H * W * 3;
  SampledBatch out;
  out.windows = windows;
  models::Batch& b = out.batch;
  b.mask = Zeros({B, T}, torch::kFloat32);
  b.timesteps = Zeros({B, T}, torch::kInt64);
  auto mask = b.mask.accessor<float, 2>();
  auto steps = b.timesteps.accessor<int64_t, 2>();
  out.has_actions = Zeros({B}, torch::kFloat32);
  out.has_proprio = Zeros({B}, torch::kFloat32);
  out.has_goal = Zeros({B}, torch::kFloat32);
  out.dataset = Zeros({B}, torch::kInt64);
  float* has_actions = out.has_actions.data_ptr<float>();
  float* has_proprio = out.has_proprio.data_ptr<float>();
  float* has_goal = out.has_goal.data_ptr<float>();
  int64_t* dataset = out.dataset.data_ptr<int64_t>();
  const int64_t P = proprio_dim_, A = action_dim_;
  torch::Tensor proprio = P ? Zeros({B, T, P}, torch::kFloat32) : torch::Tensor();
  torch::Tensor actions = A ? Zeros({B, T, A}, torch::kFloat32) : torch::Tensor();
  torch::Tensor returns = fill_returns_ ? Zeros({B, T, 1}, torch::kFloat32) : torch::Tensor();  // 0 on padding
  const double inv_scale = 1.0 / config_.return_scale;
  bool any_actions = false, any_proprio = false;
  const bool emb = !tables_.empty();
  const int64_t F = emb ? tables_[0]->dim : 0;
  std::vector<torch::Tensor> cams, goals;
  torch::Tensor feats, goal_feats;
  if (emb) {
    feats = Zeros({B, T, F}, torch::kFloat32);
    goal_feats = Zeros({B, F}, torch::kFloat32);
  } else {
    // every byte is written below (frames, or zeros on padded steps and missing goals): no
    // zero fill first, which doubled the writes of the batch's largest tensors
    for (size_t c = 0; c < cameras_.size(); ++c) {
      cams.push_back(torch::empty({B, T, 3, H, W}, torch::kUInt8));
      goals.push_back(torch::empty({B, 3, H, W}, torch::kUInt8));
    }
  }
  std::vector<uint8_t> scratch;
  for (int64_t i = 0; i < B; ++i) {
    const WindowRef& r = windows[i];
    const auto& s = *stores_.at(r.dataset);
    const StoredTrajectory& t = s.traj(r.traj);
    const bool video = s.config().modality == "video";
    dataset[i] = r.dataset;
    const int64_t start = r.end - T + 1;  // may be negative: left padding
    const int64_t first = std::max<int64_t>(start, 0);
    const int64_t count = r.end - first + 1;  // real steps
    const int64_t pad = T - count;
    for (int64_t k = 0; k < count; ++k) {
      mask[i][pad + k] = 1;
      steps[i][pad + k] = first + k;
    }
    if (emb) {
      const float* src = tables_[r.dataset]->traj[r.traj].data() + first * F;
      std::memcpy(feats.data_ptr<float>() + (i * T + pad) * F, src, static_cast<size_t>(count * F) * sizeof(float));
      if (r.goal_traj >= 0) {
        std::memcpy(goal_feats.data_ptr<float>() + i * F,
                    tables_[r.dataset]->traj[r.goal_traj].data() + r.goal_step * F, F * sizeof(float));
      } else {
        std::memcpy(goal_feats.data_ptr<float>() + i * F, tables_[r.dataset]->blank.data(), F * sizeof(float));
      }
    } else {
      for (size_t c = 0; c < cams.size(); ++c) {
        uint8_t* dst = cams[c].data_ptr<uint8_t>() + (i * T + pad) * fb;  // [count,3,H,W] contiguous
        std::memset(dst - pad * fb, 0, static_cast<size_t>(pad * fb));    // padded steps
        const uint8_t* src = s.Frame(r.traj, c, first);
        if (!src) {  // lazy: one hyperslab read for the whole window
          scratch.resize(static_cast<size_t>(count * fb));
          s.CopyFrames(r.traj, c, first, count, scratch.data());
          src = scratch.data();
        }
        for (int64_t k = 0; k < count; ++k) HwcToChw(src + k * fb, H, W, dst + k * fb);
        if (r.goal_traj >= 0) {
          const uint8_t* g = s.Frame(r.goal_traj, c, r.goal_step);
          if (!g) {
            scratch.resize(static_cast<size_t>(fb));
            s.CopyFrames(r.goal_traj, c, r.goal_step, 1, scratch.data());
            g = scratch.data();
          }
          HwcToChw(g, H, W, goals[c].data_ptr<uint8_t>() + i * fb);
        } else {
          std::memset(goals[c].data_ptr<uint8_t>() + i * fb, 0, static_cast<size_t>(fb));
        }
      }
    }
    has_goal[i] = r.goal_traj >= 0 ? 1.0f : 0.0f;
    if (P && !video && !t.proprio.empty()) {
      std::memcpy(proprio.data_ptr<float>() + (i * T + pad) * P, t.proprio.data() + first * P,
                  static_cast<size_t>(count * P) * sizeof(float));
      has_proprio[i] = 1;
      any_proprio = true;
    }
    if (A && !video && !t.actions.empty()) {
      std::memcpy(actions.data_ptr<float>() + (i * T + pad) * A, t.actions.data() + first * A,
                  static_cast<size_t>(count * A) * sizeof(float));
      has_actions[i] = 1;
      any_actions = true;
    }
    if (fill_returns_) {
      float* dst = returns.data_ptr<float>() + i * T + pad;  // [count] of [B,T,1]
      const double* rtg = returns_[r.dataset][r.traj].data() + first;
      for (int64_t k = 0; k < count; ++k) dst[k] = static_cast<float>(rtg[k] * inv_scale);
    }
  }
  if (emb) {
    b.obs[kFeaturesKey] = feats;
    b.goal[kFeaturesKey] = goal_feats;
  } else {
    for (size_t c = 0; c < cams.size(); ++c) {
      b.obs[cameras_[c]] = cams[c];
      b.goal[cameras_[c]] = goals[c];
    }
  }
  if (any_proprio) b.proprio = proprio;
  if (any_actions) b.actions = actions;
  if (fill_returns_) b.returns = returns;
  return out;
}

// ---- loader -------------------------------------------------------------------------------

SampledBatch WindowSampler::Sample(Split split, uint64_t batch_index, Shard shard) const {
  ScopedPhase phase(tables_.empty() ? "data.sample" : "data.sample_cached");
  std::vector<WindowRef> all = Draw(split, batch_index);
  if (shard.count == 1) return Assemble(all);
  const int64_t B = static_cast<int64_t>(all.size());
  if (shard.count < 1 || shard.rank < 0 || shard.rank >= shard.count || B % shard.count != 0)
    throw plex::UserError("data.batch_size " + std::to_string(B) + " cannot be split into " +
                          std::to_string(shard.count) + " equal shards (rank " + std::to_string(shard.rank) +
                          "): data.batch_size is the global batch and must be a multiple of the process count");
  const int64_t per = B / shard.count;
  return Assemble(std::vector<WindowRef>(all.begin() + shard.rank * per, all.begin() + (shard.rank + 1) * per));
}

BatchLoader::BatchLoader(std::shared_ptr<const WindowSampler> sampler, Split split, int threads, int prefetch,
                         uint64_t first_batch, Shard shard)
    : sampler_(std::move(sampler)),
      split_(split),
      shard_(shard),
      prefetch_(std::max(1, prefetch)),
      next_out_(first_batch),
      next_job_(first_batch) {
  for (int t = 0; t < threads; ++t) threads_.emplace_back([this] { Work(); });
}

BatchLoader::~BatchLoader() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_work_.notify_all();
  for (auto& t : threads_) t.join();
}

void BatchLoader::Work() {
  for (;;) {
    uint64_t job;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_work_.wait(lock, [&] { return stop_ || next_job_ < next_out_ + prefetch_; });
      if (stop_) return;
      job = next_job_++;
    }
    SampledBatch b;
    std::string err;
    try {
      b = sampler_->Sample(split_, job, shard_);
    } catch (const std::exception& e) {
      err = e.what();
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (!err.empty() && error_.empty()) error_ = err;
      ready_.emplace(job, std::move(b));
    }
    cv_ready_.notify_all();
  }
}

SampledBatch BatchLoader::Next() {
  if (threads_.empty()) return sampler_->Sample(split_, next_out_++, shard_);
  std::unique_lock<std::mutex> lock(mu_);
  cv_ready_.wait(lock, [&] { return !error_.empty() || ready_.count(next_out_); });
  if (!error_.empty()) throw plex::UserError(error_);
  SampledBatch b = std::move(ready_.at(next_out_));
  ready_.erase(next_out_++);
  lock.unlock();
  cv_work_.notify_all();
  return b;
}

}  // namespace plex::datasets
