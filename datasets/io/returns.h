// Returns-to-go as the Decision Transformer is trained on them, in the two conventions of the
// authors' code (microsoft/PLEX util/misc.py construct_rewards, util/data.py discount_cumsum).
// No torch.
//
//   reward_type native   the data's rewards (our suites: 1 on success steps, 0 otherwise)
//               sparse   0 on success steps, -1 on the others, from the per-step success flags
//                        (the reference's `sparse`, which its Robosuite ablation uses)
//   discount    g        R_t = r_t + g R_{t+1}. g = 1: the undiscounted suffix sum (the DT's).
//                        g < 1: the last step also adds the value of an absorbing tail,
//                        (success flag on the last step ? max : min) / (1 - g), max and min
//                        the largest and smallest reward of the whole set (the reference's
//                        MAX_REWARD / MIN_REWARD over the loaded data; sparse: 0 and -1)
//
// Deployment inverts the recursion, R_{t+1} = (R_t - r_t) / g, with r_t the env step's reward
// under the same reward_type (plex/deploy/controller.h), as the reference's evaluator does.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace plex::datasets {

// One trajectory's reward data; either vector may be empty when the data has none.
struct RewardTrace {
  std::string name;                // names the trajectory in errors
  std::vector<double> rewards;     // [N]
  std::vector<uint8_t> successes;  // [N] per-step success flags
};

// One step's reward under reward_type (native | sparse).
double ConventionReward(const std::string& reward_type, double reward, bool success);

// The returns-to-go of every trace, [trace][N], the tail's bounds taken over all of them.
// UserError naming the trace when it lacks what the convention reads (native: rewards;
// sparse or discount < 1: success flags).
std::vector<std::vector<double>> ReturnsToGo(const std::vector<RewardTrace>& traces, const std::string& reward_type,
                                             double discount);

}  // namespace plex::datasets
