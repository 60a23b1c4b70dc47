// The environment interface shared by every task suite: reset(seed) / step(action), images per
// camera (uint8 HWC RGB, row 0 is the top of the picture, not mirrored), proprio, full state,
// reward, success and terminated / truncated, plus the specs a dataset writer or a policy needs.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace plex::envs {

// One camera's picture: height x width x 3 bytes, RGB, row-major, first row = top.
struct Image {
  int height = 0;
  int width = 0;
  std::vector<uint8_t> rgb;  // [H, W, 3]
};

struct Observation {
  std::vector<Image> images;    // one per camera, in EnvSpec::cameras order (empty without rendering)
  std::vector<double> proprio;  // [proprio_dim]
  std::vector<double> state;    // [state_dim], what scripted experts read
};

struct StepResult {
  Observation obs;
  double reward = 0;
  bool success = false;     // the task's success criterion holds at this step
  bool terminated = false;  // the episode cannot continue (e.g. the simulation diverged)
  bool truncated = false;   // the step limit was reached
};

struct EnvSpec {
  std::string suite;  // "sawyer" | "panda"
  std::string task;
  int action_dim = 0;
  std::vector<double> action_low, action_high;
  int state_dim = 0;
  int proprio_dim = 0;
  std::vector<std::string> cameras;
  int image_height = 0;
  int image_width = 0;
  int max_episode_steps = 0;
  double control_dt = 0;  // seconds of simulated time per step()
  // Named low-dim observation keys (datasets write obs/<name>): slices of proprio or state.
  struct LowDimKey {
    std::string name;
    std::string source;  // "proprio" | "state"
    int offset = 0;
    int dim = 0;
  };
  // empty: datasets write the whole vectors as obs/proprio and obs/state (the Sawyer suite)
  std::vector<LowDimKey> lowdim_keys;
};

// How an environment is built. `cameras` lists the views to render (suite-specific names);
// `render: false` skips rendering entirely (state-only rollouts, fast expert checks).
struct EnvConfig {
  std::string task;
  bool render = true;
  int image_size = 84;               // square images; height = width
  std::vector<std::string> cameras;  // empty: the suite's default views (sawyer corner; panda
                                     // agentview, robot0_eye_in_hand)
  int max_episode_steps = 0;         // 0: the suite's default (500 for sawyer)

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("task", &task);
    a->Visit("render", &render);
    a->Visit("image_size", &image_size);
    a->Visit("cameras", &cameras);
    a->Visit("max_episode_steps", &max_episode_steps);
  }
};

class Env {
 public:
  virtual ~Env() = default;
  virtual const EnvSpec& spec() const = 0;
  // Starts an episode; every random draw of the episode comes from a generator seeded here.
  virtual Observation Reset(uint64_t seed) = 0;
  // Actions outside [action_low, action_high] are clipped. Stepping after truncation or
  // termination is an error.
  virtual StepResult Step(const std::vector<double>& action) = 0;
  // Re-renders the current state at another size / camera (pictures and videos for people).
  virtual Image Render(const std::string& camera, int height, int width) = 0;
  // Flat MuJoCo state (time, qpos, qvel, act, mocap pose) for datasets' `states` key.
  virtual std::vector<double> SimState() const = 0;
};

// A scripted expert for one task: a phase machine over the observation's state.
class Expert {
 public:
  virtual ~Expert() = default;
  virtual void Reset() {}
  // Called before Reset() with the episode's seed: experts with randomness of their own (the
  // human-like demonstrators) draw it from a generator seeded here.
  virtual void Seed(uint64_t seed) { (void)seed; }
  virtual std::vector<double> Act(const Observation& obs) = 0;
};

}  // namespace plex::envs
