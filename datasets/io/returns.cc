#include "datasets/io/returns.h"

#include <algorithm>
#include <limits>

#include "plex/core/error.h"

namespace plex::datasets {

double ConventionReward(const std::string& reward_type, double reward, bool success) {
  if (reward_type == "native") return reward;
  if (reward_type == "sparse") return success ? 0.0 : -1.0;
  throw UserError("reward_type must be native or sparse, got '" + reward_type + "'");
}

std::vector<std::vector<double>> ReturnsToGo(const std::vector<RewardTrace>& traces, const std::string& reward_type,
                                             double discount) {
  if (!(discount > 0 && discount <= 1))
    throw UserError("return_discount must be in (0, 1], got " + std::to_string(discount));
  const bool sparse = reward_type == "sparse";
  const bool tail = discount < 1;
  // the rewards under the convention, and their bounds over the whole set
  std::vector<std::vector<double>> r(traces.size());
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (size_t i = 0; i < traces.size(); ++i) {
    const RewardTrace& t = traces[i];
    if (!sparse && t.rewards.empty())
      throw UserError(t.name + " has no rewards (reward_type native reads the data's rewards)");
    if ((sparse || tail) && t.successes.empty())
      throw UserError(t.name +
                      " has no per-step 'successes' flags (reward_type sparse and return_discount < 1 read them)");
    const size_t n = sparse ? t.successes.size() : t.rewards.size();
    if (!sparse && tail && t.successes.size() != n)
      throw UserError(t.name + ": " + std::to_string(t.successes.size()) + " success flags for " + std::to_string(n) +
                      " rewards");
    r[i].resize(n);
    for (size_t s = 0; s < n; ++s) {
      r[i][s] = ConventionReward(reward_type, sparse ? 0.0 : t.rewards[s], !t.successes.empty() && t.successes[s]);
      lo = std::min(lo, r[i][s]);
      hi = std::max(hi, r[i][s]);
    }
  }
  // suffix sums, in double; the reference adds the tail at the last step itself (not one step
  // later), so a failed sparse demo ends at -1 - 1 / (1 - g)
  std::vector<std::vector<double>> out(traces.size());
  for (size_t i = 0; i < traces.size(); ++i) {
    const auto& x = r[i];
    if (x.empty()) continue;
    out[i].resize(x.size());
    double next = tail ? (traces[i].successes.back() ? hi : lo) / (1 - discount) : 0.0;
    for (size_t s = x.size(); s-- > 0;) {
      out[i][s] = x[s] + (s + 1 == x.size() ? next : discount * next);
      next = out[i][s];
    }
  }
  return out;
}

}  // namespace plex::datasets
