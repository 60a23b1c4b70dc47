// The Sawyer-style scene as tasks see it: the compiled model and data plus name lookups and the
// handful of reads and writes tasks need (object poses, joint positions, the hand).
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <cmath>
#include <string>

namespace plex::envs::sawyer {

using Vec3 = std::array<double, 3>;
using Quat = std::array<double, 4>;  // w, x, y, z (MuJoCo's order)

class Scene {
 public:
  Scene(mjModel* m, mjData* d, std::string label);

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

}  // namespace plex::envs::sawyer
