#include "envs/panda/human.h"

#include <algorithm>
#include <cmath>

namespace plex::envs::panda {
namespace {

constexpr double kOuTheta = 0.15;  // hand-noise correlation: about 7 steps (a third of a second)

double Sign(double v) { return v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0); }

}  // namespace

void HumanLikeExpert::Reset() {
  traits_.speed = rng_.Uniform(0.35, 1.0);
  traits_.noise = rng_.Uniform(0.03, 0.15);
  traits_.pause_rate = rng_.Uniform(0.0, 0.03);
  traits_.hesitation = static_cast<int>(rng_.Below(7));
  traits_.hover = rng_.Uniform(0.05, 0.14);
  const double a = rng_.Uniform(-kPi, kPi), r = rng_.Uniform(0.0, 0.06);
  traits_.approach = {r * std::cos(a), r * std::sin(a), 0.0};
  traits_.misjudge = {0, 0, 0};
  if (rng_.Uniform() < 0.4) {
    const double b = rng_.Uniform(-kPi, kPi), e = rng_.Uniform(0.01, 0.03);
    traits_.misjudge = {e * std::cos(b), e * std::sin(b), 0.0};
  }
  ou_ = {0, 0, 0};
  drift_ = 1;
  pause_left_ = 0;
  hesitate_left_ = 0;
  pending_grip_ = false;
  last_grip_ = -1;
  OnReset();
}

std::vector<double> HumanLikeExpert::Act(const Observation& obs) {
  const Intent in = Plan(StateView(obs.state));
  std::vector<double> a(in.action.begin(), in.action.end());
  // the operator's drifting pace and correlated hand noise advance every step
  drift_ = std::clamp(drift_ + 0.05 * (1 - drift_) + 0.05 * rng_.Normal(), 0.6, 1.3);
  for (auto& n : ou_) n = (1 - kOuTheta) * n + traits_.noise * std::sqrt(2 * kOuTheta) * rng_.Normal();
  auto still = [&](double grip) {
    std::fill(a.begin(), a.begin() + 6, 0.0);
    a[6] = grip;
    return a;
  };
  // hesitation: people stop for a moment before they click the gripper
  if (a[6] * last_grip_ < 0) {
    if (!pending_grip_) {
      pending_grip_ = true;
      hesitate_left_ = traits_.hesitation;
    }
    if (hesitate_left_ > 0) {
      --hesitate_left_;
      return still(last_grip_);
    }
  }
  pending_grip_ = false;
  if (a[6] != 0) last_grip_ = Sign(a[6]);
  if (pause_left_ > 0) {
    --pause_left_;
    return still(last_grip_);
  }
  if (!in.fine && rng_.Uniform() < traits_.pause_rate) pause_left_ = 3 + static_cast<int>(rng_.Below(15));
  const double pace = traits_.speed * drift_;
  for (int i = 0; i < 6; ++i) a[i] *= pace;
  const double scale = in.fine ? 0.25 : 1.0;
  for (int i = 0; i < 3; ++i) a[i] += scale * ou_[i];
  for (auto& v : a) v = std::clamp(v, -1.0, 1.0);
  return a;
}

void HumanLikeExpert::MoveTo(const Vec3& eef, const Vec3& target, double gain, Intent* out) {
  for (int i = 0; i < 3; ++i) out->action[i] = std::clamp(gain * (target[i] - eef[i]), -1.0, 1.0);
}

double HumanLikeExpert::GripperYaw(const Quat& q) {
  const Vec3 y = Rotate(q, {0, 1, 0});  // the fingers slide along the hand's y axis
  return std::atan2(y[1], y[0]);
}

void HumanLikeExpert::YawTo(const Quat& q, double yaw, double gain, Intent* out) {
  // the gripper is symmetric under a half turn: take the nearest equivalent yaw
  double e = WrapAngle(yaw - GripperYaw(q));
  if (e > kPi / 2) e -= kPi;
  if (e < -kPi / 2) e += kPi;
  out->action[5] = std::clamp(gain * e, -1.0, 1.0);
}

void HumanLikeExpert::KeepDown(const Quat& q, double gain, Intent* out) {
  // rotation vector taking the approach axis (hand z) onto world -z: z x (-ez)
  const Vec3 z = Rotate(q, {0, 0, 1});
  const Vec3 w = Cross(z, {0, 0, -1});
  out->action[3] = std::clamp(gain * w[0], -1.0, 1.0);
  out->action[4] = std::clamp(gain * w[1], -1.0, 1.0);
}

}  // namespace plex::envs::panda
