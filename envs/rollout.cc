#include "envs/rollout.h"

#include <algorithm>

#include "envs/core/rng.h"

namespace plex::envs {

EpisodeStats RunExpertEpisode(Env& env, Expert& expert, uint64_t seed, const RolloutOptions& options,
                              const std::function<void(const RecordedStep&)>& on_step) {
  // the noise stream is its own generator so noise never shifts the env's reset draws
  Rng noise(seed ^ 0xA5A5F00DDEADBEEFull);
  const auto& spec = env.spec();
  Observation obs = env.Reset(seed);
  expert.Seed(seed ^ 0x5EEDC0FFEE123457ull);
  expert.Reset();
  EpisodeStats stats;
  int run = 0;
  for (;;) {
    std::vector<double> action = expert.Act(obs);
    if (options.noise_std > 0)
      for (auto& a : action) a += options.noise_std * noise.Normal();
    for (size_t i = 0; i < action.size(); ++i)
      action[i] = std::clamp(action[i], spec.action_low[i] * (1 - 1e-5), spec.action_high[i] * (1 - 1e-5));
    StepResult r = env.Step(action);
    ++stats.length;
    if (on_step) on_step({&obs, &action, &r});
    run = r.success ? run + 1 : 0;
    if (r.success && stats.first_success < 0) stats.first_success = stats.length;
    if (run >= options.success_hold) stats.success = true;
    const bool stop = options.stop_after_success > 0 && run >= options.stop_after_success;
    if (stop || r.terminated || r.truncated) break;
    obs = std::move(r.obs);
  }
  return stats;
}

}  // namespace plex::envs
