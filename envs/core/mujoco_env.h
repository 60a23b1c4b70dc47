// The part of an environment every MuJoCo suite shares: the compiled model and data, the scene,
// the camera rig, the episode's generator, the reset / step sequence (seeding, settling,
// step counting, divergence and truncation) and the observation's images. A suite subclasses
// it with its arm and controller: how the arm starts, how the scene settles, how an action
// moves the arm, and the low-dim observation.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/core/camera_rig.h"
#include "envs/core/env.h"
#include "envs/core/mujoco_util.h"
#include "envs/core/rng.h"
#include "envs/core/scene.h"
#include "envs/core/task_base.h"

namespace plex::envs {

class MujocoEnv : public Env {
 public:
  ~MujocoEnv() override;

  const EnvSpec& spec() const override { return spec_; }
  Observation Reset(uint64_t seed) override;
  StepResult Step(const std::vector<double>& action) override;
  Image Render(const std::string& camera, int height, int width) override;
  std::vector<double> SimState() const override;

  Scene& scene() { return *scene_; }
  // The MJCF this environment was compiled from.
  const std::string& scene_xml() const { return xml_; }

 protected:
  // What a suite tells the base about its environments.
  struct Layout {
    int action_dim = 0;  // actions in [-1, 1]^action_dim
    int state_dim = 0;
    int proprio_dim = 0;
    int max_episode_steps = 0;                 // the suite's default; EnvConfig's wins when > 0
    double control_dt = 0;                     // seconds of simulated time per step
    std::vector<std::string> default_cameras;  // views when EnvConfig::cameras is empty
    std::vector<std::string> known_cameras;    // every camera the suite's scenes have
    std::vector<EnvSpec::LowDimKey> lowdim_keys;
  };

  // `suite` names the environment in errors ("<suite> task '<task>'") and in the spec.
  MujocoEnv(const std::string& suite, const EnvConfig& config);

  // Compiles `xml`, then makes the data and the scene (with the suite's finger ranges).
  void Build(std::string xml, FingerRange left = {}, FingerRange right = {});
  // After the suite's own lookups: binds the task, fills the spec and sets up the views.
  void Finish(const Layout& layout);

  mjModel* model() const { return model_.get(); }
  mjData* data() const { return data_.get(); }
  const std::string& label() const { return label_; }

 private:
  // The suite's task, owned by the suite with its own type.
  virtual TaskBase& base_task() = 0;
  // After mj_resetData, before the task's reset: the arm's start pose (draws from `rng` first).
  virtual void ResetArm(Rng& rng) = 0;
  // After the task's reset and mj_forward: the settling steps, and the suite's per-episode
  // observation state.
  virtual void Settle() = 0;
  // One control period for an action of action_dim values (size already checked).
  virtual void Act(const std::vector<double>& action) = 0;
  // obs->state and obs->proprio of the current state; the base adds the images.
  virtual void ObserveLowDim(Observation* obs) = 0;

  Observation Observe();

  std::string label_;
  EnvConfig config_;
  EnvSpec spec_;
  std::string xml_;
  ModelPtr model_;
  DataPtr data_;
  std::unique_ptr<Scene> scene_;
  CameraRig cameras_;
  Rng rng_;
  int steps_ = 0;
  bool done_ = true;
};

}  // namespace plex::envs
