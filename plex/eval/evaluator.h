// Closed-loop evaluation by the paper's protocol (docs/evaluation.md,
// "Evaluation protocol"): per episode a goal image (the first-success frame of a demo of the
// task), the last K steps as context (left padded), planner then executor at every step,
// success = the env's success flag held for `success_hold` consecutive steps, N episodes over
// seeds. `num_envs` environments run side by side: their observations go through the model
// in one batched call per step and they are stepped on `threads` threads.
//
// Episode i uses env seed `seed + i` and the goal of demo i mod n (n = the goal demos), so a
// result depends only on (model, config), not on num_envs or threads. Models with
// condition_on_returns start episode i from target_return, or (target_return_draw: uniform)
// from a draw in [target_return_low, target_return_high] by a generator seeded with the
// episode's env seed: the same episodes get the same targets whatever model is evaluated.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "plex/core/config.h"

namespace plex::models {
class PolicyImpl;
}
namespace plex::distributed {
class Group;
}

namespace plex::eval {

struct EvalConfig {
  std::string task;  // suite task name (envs/registry.h)
  int episodes = 50;
  uint64_t seed = 1000;  // env seed of episode 0
  int max_steps = 0;     // 0: the suite's horizon (500 Meta-World-style, 700 Robosuite-style)
  int success_hold = 5;
  int num_envs = 8;                    // environments stepped side by side (batched inference)
  int threads = 2;                     // env stepping threads
  std::string mode = "plex";           // plex | ex_only (see plex/deploy/controller.h)
  std::string goal_source = "expert";  // expert: first-success frames of noise-free expert
                                       //   demos run with seeds goal_seed + j; demos: goal_demos
  uint64_t goal_seed = 900000;
  int goal_demos_count = 10;        // number of distinct goal demos
  int goal_demos_first = 0;         // goal_source = demos: demos goal_demos_first, +1, ... of the file
  std::string goal_demos;           // goal_source = demos: a Robomimic file of the task
  std::vector<int> video_episodes;  // episodes to record as MP4 (labelled success / failure)
  std::string video_dir;            // where videos go (required when video_episodes is set)
  int video_size = 168;             // rendered size of video frames
  // models with condition_on_returns: the episode's initial return-to-go (reward units), then
  // (R - r) / return_discount after each step's reward r under reward_type (DT convention at
  // the defaults: it drops by every reward received; plex/deploy/controller.h). return_scale,
  // reward_type and return_discount = the training data's.
  std::string target_return_draw = "fixed";  // fixed: target_return | uniform: per episode in
  double target_return = 0;                  //   [target_return_low, target_return_high]
  double target_return_low = 0;
  double target_return_high = 0;
  double return_scale = 1;
  std::string reward_type = "native";  // native | sparse
  double return_discount = 1;          // (0, 1]

  template <class A>
  void Serialize(A* a) {
    a->Visit("task", &task, Required("a task name, see `plex envs list`"));
    a->Visit("episodes", &episodes, AtLeast(1));
    a->Visit("seed", &seed);
    a->Visit("max_steps", &max_steps, AtLeast(0));
    a->Visit("success_hold", &success_hold, AtLeast(1));
    a->Visit("num_envs", &num_envs, AtLeast(1));
    a->Visit("threads", &threads, AtLeast(1));
    a->Visit("mode", &mode, {"plex", "ex_only"});
    a->Visit("goal_source", &goal_source, {"expert", "demos"});
    a->Visit("goal_seed", &goal_seed);
    a->Visit("goal_demos_count", &goal_demos_count, AtLeast(1));
    a->Visit("goal_demos", &goal_demos,
             CheckedIf(goal_source == "demos", "goal_source = demos") & Required("a Robomimic file of the task"));
    a->Visit("goal_demos_first", &goal_demos_first, AtLeast(0));
    a->Visit("video_episodes", &video_episodes);  // each in [0, episodes) (Check)
    a->Visit("video_dir", &video_dir, CheckedIf(!video_episodes.empty(), "video_episodes is set") & Required());
    a->Visit("video_size", &video_size, AtLeast(16) & AtMost(1024));
    a->Visit("target_return_draw", &target_return_draw, {"fixed", "uniform"});
    a->Visit("target_return", &target_return);
    a->Visit("target_return_low", &target_return_low);
    a->Visit("target_return_high", &target_return_high);  // uniform: >= target_return_low (Check)
    a->Visit("return_scale", &return_scale, Above(0));
    a->Visit("reward_type", &reward_type, {"native", "sparse"});
    a->Visit("return_discount", &return_discount, Above(0) & AtMost(1));
  }
  void Check(ConfigChecker* c) const;
  // An eval config as it sits in a run's evaluation: keys are named eval.*.
  void Validate(const std::string& where) const;
};

struct EpisodeResult {
  int episode = 0;
  uint64_t seed = 0;
  bool success = false;
  int length = 0;            // steps taken (an episode ends once success has held)
  int first_success = -1;    // first step (1-based) with the flag set, -1 if never
  std::string video;         // path if recorded
  double target_return = 0;  // its initial return-to-go (models with condition_on_returns)
};

struct EvalResult {
  std::string task;
  std::vector<EpisodeResult> episodes;
  double success_rate = 0;  // fraction in [0, 1]
  int64_t env_steps = 0;
  double seconds = 0;      // the episodes' wall time (goal frames and env building excluded)
  int goal_fallbacks = 0;  // goal demos without a success flag: their last frame is the goal
  double env_steps_per_s() const { return seconds > 0 ? env_steps / seconds : 0; }
};

// Runs config.episodes episodes of `model` (in eval mode; its train/eval mode is restored
// afterwards) on config.task. The envs render the
// model's cameras at its image_size; the policy runs on the device the model is on. Goal
// frames: goal_source expert = the observation returned by the first step whose success flag
// is set in a noise-free expert episode (seed goal_seed + j), built once per call; demos =
// frame k of demo goal_demos_first + j of `goal_demos`, k the first step with its `successes`
// flag set (the training sampler's first-success frame). Videos go to
// <video_dir>/<task>-epNNN-<success|failure>.mp4. Batched inference makes results equal across
// num_envs and threads up to floating-point differences of batch composition.
EvalResult Evaluate(const std::shared_ptr<models::PolicyImpl>& model, const EvalConfig& config);
// The same over the ranks of a data-parallel job (`plex eval --nproc N`, torchrun): rank r of N
// runs episodes r, r + N, r + 2N, ... and every rank returns the whole result, gathered with an
// all-reduce. Episode i keeps env seed seed + i and goal i mod n, so the episodes are those of
// one process (up to the batch-composition differences noted above); each video is written by
// the rank that ran its episode; `seconds` is the wall time of the whole evaluation. A null or
// one-rank group is the one-process call.
EvalResult Evaluate(const std::shared_ptr<models::PolicyImpl>& model, const EvalConfig& config,
                    distributed::Group* group);

// The initial return-to-go of the episode with env seed `episode_seed` (see EvalConfig).
double EpisodeTargetReturn(const EvalConfig& config, uint64_t episode_seed);

// One CSV row per episode (episode, seed, success, length, first_success, video), atomically.
void WriteEpisodesCsv(const EvalResult& result, const std::string& path);

}  // namespace plex::eval
