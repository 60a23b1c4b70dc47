#include "plex/deploy/controller.h"

#include <torch/torch.h>

#include <set>
#include <sstream>

#include "datasets/io/returns.h"
#include "plex/checkpoint/checkpoint.h"
#include "plex/core/error.h"
#include "plex/models/plex_model.h"

namespace plex::deploy {
namespace {

using models::TensorMap;
using torch::indexing::Slice;

// Drops the oldest row of a [K,...] buffer and appends `row` [...] as the newest.
torch::Tensor Push(const torch::Tensor& buffer, const torch::Tensor& row) {
  return torch::cat({buffer.index({Slice(1)}), row.unsqueeze(0)}, 0);  // [K,...]
}

std::string ShapeString(const std::vector<int64_t>& s) {
  std::ostringstream o;
  o << "[";
  for (size_t i = 0; i < s.size(); ++i) o << (i ? "," : "") << s[i];
  o << "]";
  return o.str();
}

}  // namespace

struct Controller::Impl {
  // One environment's last K steps (left padded: mask 0, everything else 0).
  struct History {
    bool reset = false;
    int64_t t = 0;                    // steps since Reset
    double return_to_go = 0;          // the target, updated by every step's reward
    TensorMap goal;                   // raw goal: camera -> [3,H,W] uint8, or "state" [F]
    torch::Tensor goal_token;         // [h] (incremental PLEX)
    torch::Tensor goal_image;         // [h] (ex_only)
    TensorMap obs;                    // raw path: camera -> [K,3,H,W] uint8, or "state" [K,F]
    torch::Tensor proprio;            // raw path: [K,P]
    torch::Tensor image, integrated;  // incremental path: [K,h]
    torch::Tensor actions;            // [K,A] the actions returned, 0 at the current step
    torch::Tensor returns;            // [K,1]
    torch::Tensor mask;               // [K] float
    torch::Tensor timesteps;          // [K] int64
  };

  std::shared_ptr<models::PolicyImpl> model;
  models::PlexModelImpl* plex = nullptr;  // model, when it is PLEX
  ControllerOptions options;
  torch::Device device{torch::kCPU};
  int64_t K = 0, A = 0, P = 0, h = 0;
  bool incremental = false;  // PLEX with options.incremental
  bool ex_only = false;
  bool lowdim = false;
  std::vector<std::string> cameras;
  int image_size = 0;
  std::vector<History> histories;

  torch::TensorOptions Float() const { return torch::TensorOptions().dtype(torch::kFloat).device(device); }

  // Observation -> camera -> [3,H,W] uint8 (or "state" -> [F] float) on the device; sizes
  // checked against the model config. `what` names the observation in errors.
  TensorMap ObsTensors(const envs::Observation& o, const std::string& what) const {
    TensorMap out;
    if (lowdim) {
      const auto& c = model->config();
      if (static_cast<int>(o.state.size()) != c.obs.lowdim_dim)
        throw UserError("deploy policy: " + what + ": state has " + std::to_string(o.state.size()) +
                        " values, the model expects obs.lowdim_dim = " + std::to_string(c.obs.lowdim_dim));
      out["state"] = torch::tensor(o.state, torch::kDouble).to(Float());  // [F]
      return out;
    }
    if (o.images.size() != cameras.size()) {
      std::string names;
      for (const auto& c : cameras) names += (names.empty() ? "" : ", ") + c;
      throw UserError("deploy policy: " + what + " has " + std::to_string(o.images.size()) +
                      " images, the model expects one per camera (" + names + "); is the env rendering?");
    }
    for (size_t i = 0; i < cameras.size(); ++i) {
      const auto& img = o.images[i];
      const std::vector<int64_t> got{img.height, img.width, 3};
      if (img.height != image_size || img.width != image_size ||
          img.rgb.size() != static_cast<size_t>(img.height) * img.width * 3)
        throw UserError("deploy policy: " + what + ": camera '" + cameras[i] + "' image is " + ShapeString(got) + " (" +
                        std::to_string(img.rgb.size()) + " bytes), the model expects " +
                        ShapeString({image_size, image_size, 3}) + " HWC RGB (obs.image.image_size)");
      auto hwc = torch::from_blob(const_cast<uint8_t*>(img.rgb.data()), {img.height, img.width, 3}, torch::kUInt8);
      out[cameras[i]] = hwc.permute({2, 0, 1}).contiguous().to(device);  // [3,H,W]
    }
    return out;
  }

  torch::Tensor ProprioTensor(const envs::Observation& o, const std::string& what) const {
    if (P == 0) return {};
    if (static_cast<int64_t>(o.proprio.size()) != P)
      throw UserError("deploy policy: " + what + ": proprio has " + std::to_string(o.proprio.size()) +
                      " values, the model expects proprio_dim = " + std::to_string(P));
    return torch::tensor(o.proprio, torch::kDouble).to(Float());  // [P]
  }

  // Stacks per-env maps of [...] into [n,...].
  static TensorMap StackMaps(const std::vector<TensorMap>& maps) {
    TensorMap out;
    for (const auto& [k, v] : maps.front()) {
      std::vector<torch::Tensor> parts;
      for (const auto& m : maps) parts.push_back(m.at(k));
      out[k] = torch::stack(parts);
    }
    return out;
  }
};

Controller::Controller(std::shared_ptr<models::PolicyImpl> model, ControllerOptions options)
    : impl_(std::make_unique<Impl>()) {
  auto& s = *impl_;
  if (!model) throw UserError("deploy policy: no model");
  if (!(options.return_scale > 0))
    throw UserError("deploy policy: return_scale must be > 0, got " + std::to_string(options.return_scale));
  if (options.reward_type != "native" && options.reward_type != "sparse")
    throw UserError("deploy policy: reward_type must be native or sparse, got '" + options.reward_type + "'");
  if (!(options.return_discount > 0 && options.return_discount <= 1))
    throw UserError("deploy policy: return_discount must be in (0, 1], got " + std::to_string(options.return_discount));
  if (options.num_envs < 1)
    throw UserError("deploy policy: num_envs must be >= 1, got " + std::to_string(options.num_envs));
  if (options.mode != "plex" && options.mode != "ex_only")
    throw UserError("deploy policy: mode must be plex or ex_only, got '" + options.mode + "'");
  try {
    s.device = torch::Device(options.device);
  } catch (const c10::Error&) {
    throw UserError("deploy policy: unknown device '" + options.device + "' (cpu, cuda, cuda:N)");
  }
  s.model = std::move(model);
  s.plex = dynamic_cast<models::PlexModelImpl*>(s.model.get());
  const auto& c = s.model->config();
  if (options.mode == "ex_only" && !s.plex)
    throw UserError("deploy policy: mode ex_only needs a PLEX model (the executor alone), this one is '" + c.kind +
                    "'");
  s.options = options;
  s.model->to(s.device);
  s.model->eval();
  s.K = c.planner.context;
  s.A = c.action_dim;
  s.P = c.proprio_dim;
  s.h = c.hidden;
  s.incremental = s.plex && options.incremental;
  s.ex_only = options.mode == "ex_only";
  s.lowdim = c.obs.kind == "lowdim";
  s.cameras = c.obs.image.cameras;
  s.image_size = c.obs.image.image_size;
  s.histories.resize(options.num_envs);
}

Controller Controller::FromCheckpoint(const std::string& checkpoint_dir, ControllerOptions options) {
  torch::Device device(torch::kCPU);
  try {
    device = torch::Device(options.device);
  } catch (const c10::Error&) {
    throw UserError("deploy policy: unknown device '" + options.device + "' (cpu, cuda, cuda:N)");
  }
  return Controller(checkpoint::LoadPolicy(checkpoint_dir, device), options);
}

Controller::~Controller() = default;
Controller::Controller(Controller&&) noexcept = default;
Controller& Controller::operator=(Controller&&) noexcept = default;

const ControllerOptions& Controller::options() const { return impl_->options; }
int Controller::context() const { return static_cast<int>(impl_->K); }

void Controller::Reset(int env, const envs::Observation& goal) {
  auto& s = *impl_;
  if (env < 0 || env >= static_cast<int>(s.histories.size()))
    throw UserError("deploy policy: Reset: env " + std::to_string(env) + " is out of range [0, " +
                    std::to_string(s.histories.size()) + ")");
  torch::NoGradGuard no_grad;
  Impl::History hist;
  hist.reset = true;
  const int64_t K = s.K;
  // the goal is only read by PLEX (DT and MLP-BC take no task specification)
  if (s.plex) {
    hist.goal = s.ObsTensors(goal, "goal");
    if (s.incremental || s.ex_only) {
      TensorMap g;
      for (const auto& [k, v] : hist.goal) g[k] = v.unsqueeze(0);  // [1,...]
      torch::Tensor image;
      hist.goal_token = s.plex->EmbedGoal(g, 1, &image).squeeze(0);  // [h]
      hist.goal_image = image.squeeze(0);                            // [h]
    }
  }
  if (s.incremental) {
    hist.image = torch::zeros({K, s.h}, s.Float());
    hist.integrated = torch::zeros({K, s.h}, s.Float());
  } else {
    // raw buffers get their shapes from the first observation
    if (s.P > 0) hist.proprio = torch::zeros({K, s.P}, s.Float());
  }
  hist.actions = torch::zeros({K, s.A}, s.Float());
  hist.returns = torch::zeros({K, 1}, s.Float());
  hist.return_to_go = s.options.target_return;
  hist.mask = torch::zeros({K}, s.Float());
  hist.timesteps = torch::zeros({K}, s.Float().dtype(torch::kLong));
  s.histories[env] = std::move(hist);
}

void Controller::AddReward(int env, double reward, bool success) {
  auto& s = *impl_;
  if (env < 0 || env >= static_cast<int>(s.histories.size()))
    throw UserError("deploy policy: AddReward: env " + std::to_string(env) + " is out of range [0, " +
                    std::to_string(s.histories.size()) + ")");
  // the inverse of the training recursion R_t = r_t + g R_{t+1} (the reference's evaluator)
  auto& rtg = s.histories[env].return_to_go;
  rtg = (rtg - datasets::ConventionReward(s.options.reward_type, reward, success)) / s.options.return_discount;
}

void Controller::AddReward(int env, double reward) {
  if (impl_->options.reward_type != "native")
    throw UserError("deploy policy: AddReward without a success flag, but reward_type is '" +
                    impl_->options.reward_type + "' (its rewards come from the flags)");
  AddReward(env, reward, false);
}

void Controller::SetTargetReturn(int env, double target_return) {
  auto& s = *impl_;
  if (env < 0 || env >= static_cast<int>(s.histories.size()) || !s.histories[env].reset)
    throw UserError("deploy policy: SetTargetReturn: env " + std::to_string(env) + " is out of range [0, " +
                    std::to_string(s.histories.size()) + ") or not Reset");
  if (s.histories[env].t > 0)
    throw UserError("deploy policy: SetTargetReturn: env " + std::to_string(env) + " has already acted since Reset");
  s.histories[env].return_to_go = target_return;
}

std::vector<std::vector<double>> Controller::ActBatch(const std::vector<int>& envs,
                                                      const std::vector<const envs::Observation*>& observations) {
  auto& s = *impl_;
  if (envs.size() != observations.size())
    throw UserError("deploy policy: ActBatch got " + std::to_string(envs.size()) + " env indices and " +
                    std::to_string(observations.size()) + " observations");
  if (envs.empty()) return {};
  std::set<int> seen;
  for (int e : envs) {
    if (e < 0 || e >= static_cast<int>(s.histories.size()))
      throw UserError("deploy policy: env " + std::to_string(e) + " is out of range [0, " +
                      std::to_string(s.histories.size()) + ")");
    if (!seen.insert(e).second)
      throw UserError("deploy policy: env " + std::to_string(e) + " appears twice in ActBatch");
    if (!s.histories[e].reset) throw UserError("deploy policy: env " + std::to_string(e) + " acts before Reset");
  }
  torch::NoGradGuard no_grad;
  const int64_t n = envs.size(), K = s.K;

  // the new step of every env: tensors, validated
  std::vector<TensorMap> obs(n);
  std::vector<torch::Tensor> proprio(n);
  for (int64_t i = 0; i < n; ++i) {
    if (!observations[i]) throw UserError("deploy policy: observation for env " + std::to_string(envs[i]) + " is null");
    const std::string what = "observation of env " + std::to_string(envs[i]);
    obs[i] = s.ObsTensors(*observations[i], what);
    proprio[i] = s.ProprioTensor(*observations[i], what);
  }

  if (s.incremental) {
    // one encoder call for the new frames of all envs
    TensorMap batch_obs = Impl::StackMaps(obs);                                                 // each [n,...]
    for (auto& [k, v] : batch_obs) v = v.unsqueeze(1);                                          // [n,1,...]
    torch::Tensor batch_prop = s.P > 0 ? torch::stack(proprio).unsqueeze(1) : torch::Tensor();  // [n,1,P]
    models::PlexEmbeddings step = s.plex->EmbedSteps(batch_obs, batch_prop, n, 1);
    for (int64_t i = 0; i < n; ++i) {
      auto& hist = s.histories[envs[i]];
      hist.image = Push(hist.image, step.image[i][0]);  // [K,h]
      hist.integrated = Push(hist.integrated, step.integrated[i][0]);
    }
  } else {
    for (int64_t i = 0; i < n; ++i) {
      auto& hist = s.histories[envs[i]];
      for (const auto& [k, v] : obs[i]) {
        auto& buf = hist.obs[k];
        if (!buf.defined()) {
          auto sizes = v.sizes().vec();
          sizes.insert(sizes.begin(), K);
          buf = torch::zeros(sizes, v.options());  // [K,...]
        }
        buf = Push(buf, v);
      }
      if (s.P > 0) hist.proprio = Push(hist.proprio, proprio[i]);
    }
  }
  for (int64_t i = 0; i < n; ++i) {
    auto& hist = s.histories[envs[i]];
    hist.actions = Push(hist.actions, torch::zeros({s.A}, s.Float()));  // the current slot: 0
    hist.returns = Push(hist.returns, torch::full({1}, hist.return_to_go / s.options.return_scale, s.Float()));
    hist.mask = Push(hist.mask, torch::scalar_tensor(1.0, s.Float()));
    hist.timesteps = Push(hist.timesteps, torch::scalar_tensor(hist.t, s.Float().dtype(torch::kLong)));
    ++hist.t;
  }

  // the windows of all envs, [n,K,...]
  auto gather = [&](torch::Tensor Impl::History::*field) {
    std::vector<torch::Tensor> parts;
    for (int e : envs) parts.push_back(s.histories[e].*field);
    return torch::stack(parts);
  };
  const auto& c = s.model->config();
  torch::Tensor mask = gather(&Impl::History::mask);                                                   // [n,K]
  torch::Tensor timesteps = gather(&Impl::History::timesteps);                                         // [n,K]
  torch::Tensor actions = gather(&Impl::History::actions);                                             // [n,K,A]
  torch::Tensor returns = c.condition_on_returns ? gather(&Impl::History::returns) : torch::Tensor();  // [n,K,1]
  torch::Tensor goal_image;                                                                            // [n,h], ex_only
  if (s.ex_only) goal_image = gather(&Impl::History::goal_image);

  torch::Tensor act;  // [n,A]
  if (s.incremental) {
    models::PlexEmbeddings e;
    e.image = gather(&Impl::History::image);            // [n,K,h]
    e.integrated = gather(&Impl::History::integrated);  // [n,K,h]
    e.action = s.plex->EmbedActions(actions, n, K);
    e.ret = s.plex->EmbedReturns(returns, n, K);
    if (!s.ex_only) e.goal = gather(&Impl::History::goal_token);  // [n,h]
    act = s.plex->ActFromEmbeddings(e, mask, timesteps, goal_image);
  } else {
    models::Batch b;
    std::vector<TensorMap> obs_windows, goals;
    for (int e : envs) {
      obs_windows.push_back(s.histories[e].obs);
      goals.push_back(s.histories[e].goal);
    }
    b.obs = Impl::StackMaps(obs_windows);                      // [n,K,...]
    if (s.plex) b.goal = Impl::StackMaps(goals);               // [n,...]
    if (s.P > 0) b.proprio = gather(&Impl::History::proprio);  // [n,K,P]
    b.actions = actions;
    b.returns = returns;
    b.mask = mask;
    b.timesteps = timesteps;
    if (s.ex_only) {
      models::PlexEmbeddings e = s.plex->Embed(b, /*with_goal=*/false);
      act = s.plex->ActFromEmbeddings(e, mask, timesteps, goal_image);
    } else {
      act = s.model->Act(b);
    }
  }
  TORCH_CHECK(act.dim() == 2 && act.size(0) == n && act.size(1) == s.A, "deploy policy: the model returned actions ",
              act.sizes(), ", expected [", n, ",", s.A, "]");

  // the chosen actions become their steps' action tokens next time
  act = act.to(torch::kFloat);
  auto cpu = act.to(torch::kCPU, torch::kDouble).contiguous();
  std::vector<std::vector<double>> out(n);
  for (int64_t i = 0; i < n; ++i) {
    auto& hist = s.histories[envs[i]];
    hist.actions.index_put_({K - 1}, act[i]);
    const double* p = cpu[i].data_ptr<double>();
    out[i].assign(p, p + s.A);
  }
  return out;
}

}  // namespace plex::deploy
