#include "envs/sawyer/task.h"

#include <algorithm>
#include <stdexcept>

namespace plex::envs::sawyer {

StateView::StateView(const std::vector<double>& s) {
  if (s.size() != 39)
    throw std::invalid_argument("sawyer expert: state has " + std::to_string(s.size()) + " values, expected 39");
  hand = {s[0], s[1], s[2]};
  opening = s[3];
  pos1 = {s[4], s[5], s[6]};
  quat1 = {s[7], s[8], s[9], s[10]};
  pos2 = {s[11], s[12], s[13]};
  quat2 = {s[14], s[15], s[16], s[17]};
  goal = {s[36], s[37], s[38]};
}

std::vector<double> MoveTo(const Vec3& hand, const Vec3& target, double p, double grip) {
  std::vector<double> a(4);
  for (int i = 0; i < 3; ++i) a[i] = std::clamp(p * (target[i] - hand[i]), -1.0, 1.0);
  a[3] = grip;
  return a;
}

}  // namespace plex::envs::sawyer
