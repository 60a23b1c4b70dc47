#include "envs/core/mujoco_env.h"

#include <stdexcept>

#include "plex/core/error.h"

namespace plex::envs {

std::string TaskSceneXml(const std::string& head, const TaskBase& task, const std::string& tail) {
  std::string xml = head;
  xml += task.WorldXml();
  xml += "  </worldbody>\n";
  xml += tail;
  xml += task.ExtraXml();
  xml += "</mujoco>\n";
  return xml;
}

MujocoEnv::MujocoEnv(const std::string& suite, const EnvConfig& config)
    : label_(suite + " task '" + config.task + "'"), config_(config), cameras_(label_) {
  spec_.suite = suite;
  spec_.task = config.task;
}

MujocoEnv::~MujocoEnv() = default;

void MujocoEnv::Build(std::string xml, FingerRange left, FingerRange right) {
  xml_ = std::move(xml);
  model_ = LoadModelFromXml(xml_, label_);
  data_.reset(mj_makeData(model_.get()));
  scene_ = std::make_unique<Scene>(model_.get(), data_.get(), label_, left, right);
}

void MujocoEnv::Finish(const Layout& layout) {
  base_task().Bind(*scene_);
  spec_.action_dim = layout.action_dim;
  spec_.action_low.assign(layout.action_dim, -1.0);
  spec_.action_high.assign(layout.action_dim, 1.0);
  spec_.state_dim = layout.state_dim;
  spec_.proprio_dim = layout.proprio_dim;
  spec_.max_episode_steps = config_.max_episode_steps > 0 ? config_.max_episode_steps : layout.max_episode_steps;
  spec_.control_dt = layout.control_dt;
  spec_.lowdim_keys = layout.lowdim_keys;
  if (config_.render) {
    if (config_.cameras.empty()) config_.cameras = layout.default_cameras;
    cameras_.SetViews(model_.get(), config_.cameras, config_.image_size, layout.known_cameras);
    spec_.cameras = config_.cameras;
    spec_.image_height = spec_.image_width = config_.image_size;
  }
}

Observation MujocoEnv::Reset(uint64_t seed) {
  rng_.Seed(seed);
  mj_resetData(model_.get(), data_.get());
  ResetArm(rng_);
  base_task().Reset(*scene_, rng_);
  mj_forward(model_.get(), data_.get());
  Settle();
  data_->time = 0;
  steps_ = 0;
  done_ = false;
  return Observe();
}

StepResult MujocoEnv::Step(const std::vector<double>& action) {
  if (done_) throw std::logic_error(label_ + ": step() after the episode ended; call reset()");
  if (static_cast<int>(action.size()) != spec_.action_dim)
    throw plex::UserError(label_ + ": action has " + std::to_string(action.size()) + " values, expected " +
                          std::to_string(spec_.action_dim));
  Act(action);
  ++steps_;
  StepResult r;
  // a diverged simulation resets itself inside MuJoCo and warns; end the episode instead
  const bool diverged = data_->warning[mjWARN_BADQACC].number > 0;
  r.obs = Observe();
  r.success = base_task().Success(*scene_);
  r.reward = base_task().Reward(*scene_);
  r.terminated = diverged;
  r.truncated = steps_ >= spec_.max_episode_steps;
  done_ = r.terminated || r.truncated;
  return r;
}

Observation MujocoEnv::Observe() {
  Observation obs;
  ObserveLowDim(&obs);
  cameras_.Observe(model_.get(), data_.get(), &obs.images);
  return obs;
}

Image MujocoEnv::Render(const std::string& camera, int height, int width) {
  return cameras_.Render(model_.get(), data_.get(), camera, height, width);
}

std::vector<double> MujocoEnv::SimState() const { return FlatSimState(model_.get(), data_.get()); }

}  // namespace plex::envs
