// A compiled scene as tasks see it: the model and data plus name lookups and the handful of
// reads and writes tasks need (object poses, joint positions, the hand). Every suite names its
// tool-centre site "tcp", its finger joints "finger_l" / "finger_r" and its goal marker "goal".
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <cmath>
#include <string>

namespace plex::envs {

using Vec3 = std::array<double, 3>;
using Quat = std::array<double, 4>;  // w, x, y, z (MuJoCo's order)

// A finger joint's value when fully open and fully closed (the suites' grippers differ).
struct FingerRange {
  double open = 0.0;
  double closed = 0.037;
};

class Scene {
 public:
  Scene(mjModel* m, mjData* d, std::string label, FingerRange left = {}, FingerRange right = {});

  mjModel* model() const { return m_; }
  mjData* data() const { return d_; }

  // ids; a missing name throws with the task name in the message
  int Body(const std::string& name) const;
  int Site(const std::string& name) const;
  int Joint(const std::string& name) const;
  int Geom(const std::string& name) const;

  // world-frame poses after the last mj_forward / mj_step
  Vec3 BodyPos(int body) const;
  Quat BodyQuat(int body) const;
  Vec3 SitePos(int site) const;
  Vec3 GeomPos(int geom) const;

  // reset-time writes: a body without joints is moved in the model (each env owns its model)
  void SetBodyPos(int body, const Vec3& p);
  void SetBodyQuat(int body, const Quat& q);
  void SetSitePos(int site, const Vec3& p);  // site position in its parent body's frame
  // a free joint's pose (position + quaternion), zero velocity
  void SetFreePose(int joint, const Vec3& p, const Quat& q = {1, 0, 0, 0});
  Vec3 FreePos(int joint) const;
  // hinge / slide joint value and velocity
  double Qpos(int joint) const;
  void SetQpos(int joint, double value);

  // the hand: the point between the fingertips, and the finger opening in [0, 1] (1 = open)
  Vec3 Hand() const;
  double Opening() const;

  // the goal marker (a site drawn in the images); tasks place it at reset
  void SetGoalMarker(const Vec3& world_pos);

 private:
  mjModel* m_;
  mjData* d_;
  std::string label_;
  FingerRange range_l_, range_r_;
  int tcp_ = -1, finger_l_ = -1, finger_r_ = -1, goal_ = -1;
};

inline double Dist(const Vec3& a, const Vec3& b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}
inline double DistXY(const Vec3& a, const Vec3& b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1];
  return std::sqrt(dx * dx + dy * dy);
}
inline Vec3 Add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 Sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 Scale(const Vec3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline double Dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 Cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

inline constexpr double kPi = 3.14159265358979323846;

// v rotated by the unit quaternion q (w, x, y, z)
inline Vec3 Rotate(const Quat& q, const Vec3& v) {
  // t = 2 (q.xyz x v); v' = v + w t + q.xyz x t
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  const Vec3 t = {2 * (y * v[2] - z * v[1]), 2 * (z * v[0] - x * v[2]), 2 * (x * v[1] - y * v[0])};
  return {v[0] + w * t[0] + (y * t[2] - z * t[1]), v[1] + w * t[1] + (z * t[0] - x * t[2]),
          v[2] + w * t[2] + (x * t[1] - y * t[0])};
}
// Rodrigues: v rotated by `angle` about the unit vector `axis`
inline Vec3 RotateAbout(const Vec3& v, const Vec3& axis, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return Add(Add(Scale(v, c), Scale(Cross(axis, v), s)), Scale(axis, Dot(axis, v) * (1 - c)));
}
// the angle of a rotation about a known unit axis, from its quaternion
inline double AngleAbout(const Quat& q, const Vec3& axis) {
  return 2 * std::atan2(q[1] * axis[0] + q[2] * axis[1] + q[3] * axis[2], q[0]);
}
// the quaternion of a rotation by `angle` about world z
inline Quat YawQuat(double angle) { return {std::cos(angle / 2), 0, 0, std::sin(angle / 2)}; }

}  // namespace plex::envs
