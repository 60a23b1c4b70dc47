// The deployment API: a trained policy acting in closed loop, one observation at a time.
//
//   plex::deploy::Controller policy = plex::deploy::Controller::FromCheckpoint("runs/ft/best");
//   policy.Reset(goal_observation);          // the task: a goal image (first-success frame)
//   while (...) action = policy.Act(obs);     // keeps the last K steps itself
//
// Batched form for evaluators: `num_envs` independent histories, one model call per step for
// all of them (Reset(i, goal), ActBatch(envs, observations)).
//
// For PLEX in eval mode (centre crop, no dropout) the image encoder is deterministic, so each
// new frame is encoded once and its per-step embeddings are kept with the history; the
// planner and executor then run on the stored window. The authors' evaluator re-encodes all
// K frames at every step. Other models (DT, MLP-BC) or `incremental: false` call
// models::PolicyImpl::Act on the padded raw window (the reference's behaviour).
//
// Modes:
//   plex     planner then executor (the paper's deployment)
//   ex_only  the executor alone with the goal image's embedding as the target of every step
//            (the paper's "EX-only zero-shot" baseline)
//
// History contents: timesteps count from Reset (0 at the first Act); a step's action slot
// holds the action Act returned for it, and 0 for the current step (as the reference
// evaluator pads it), which matters only for models whose action tokens are not masked.
//
// Observations: images in the model's camera order (config.obs.image.cameras), each
// image_size x image_size RGB; proprio of proprio_dim doubles when the model has proprio;
// low-dim models (obs.kind lowdim) read Observation::state. Wrong sizes are a UserError
// naming the camera and both shapes.
//
// This header has no torch: experiment files and tools can include it cheaply.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/core/env.h"

namespace plex::models {
class PolicyImpl;
}

namespace plex::deploy {

struct ControllerOptions {
  int num_envs = 1;            // independent histories
  std::string mode = "plex";   // plex | ex_only
  bool incremental = true;     // reuse the history's embeddings (PLEX only)
  std::string device = "cpu";  // torch::Device string: cpu, cuda, cuda:1, ...
  // Models with condition_on_returns: the return-to-go at an episode's first step, in reward
  // units (per env: SetTargetReturn). After each step it becomes (R - r) / return_discount,
  // r the step's reward under reward_type (datasets/io/returns.h), the inverse of the training
  // recursion R_t = r_t + g R_{t+1} (with g = 1: the DT's R - r); without AddReward calls it
  // stays constant. The model sees it divided by return_scale. All three must be the
  // training data's (data.return_scale, data.reward_type, data.return_discount).
  double target_return = 0.0;
  double return_scale = 1.0;
  std::string reward_type = "native";  // native | sparse (0 on success steps, -1 otherwise)
  double return_discount = 1.0;        // (0, 1]
};

class Controller {
 public:
  // `model` is put in eval mode. Its cameras must match the observations' image order.
  Controller(std::shared_ptr<models::PolicyImpl> model, ControllerOptions options = {});
  static Controller FromCheckpoint(const std::string& checkpoint_dir, ControllerOptions options = {});
  ~Controller();
  Controller(Controller&&) noexcept;
  Controller& operator=(Controller&&) noexcept;

  // Clears history `env` and sets its goal (images in camera order; proprio ignored).
  void Reset(int env, const envs::Observation& goal);
  void Reset(const envs::Observation& goal) { Reset(0, goal); }

  // Appends each observation to its history and returns one action per entry of `envs`
  // (distinct indices), computed in one batched model call. Timesteps count from Reset.
  std::vector<std::vector<double>> ActBatch(const std::vector<int>& envs,
                                            const std::vector<const envs::Observation*>& observations);
  std::vector<double> Act(const envs::Observation& obs) { return ActBatch({0}, {&obs})[0]; }

  // The env step's reward and success flag for the action last returned for `env`: that
  // history's return-to-go is updated before the next step (no effect on models without
  // returns). The two-argument form has no flag and is only for reward_type native.
  void AddReward(int env, double reward, bool success);
  void AddReward(int env, double reward);
  // The return-to-go of history `env`'s next first step (call after Reset; per-episode targets).
  void SetTargetReturn(int env, double target_return);

  const ControllerOptions& options() const;
  int context() const;  // K

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace plex::deploy
