#include "envs/panda/task.h"

#include <cmath>

namespace plex::envs::panda {
namespace {

bool BodyTouches(const Scene& s, int geom, int body) {
  const mjModel* m = s.model();
  const mjData* d = s.data();
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    if ((c.geom1 == geom && m->geom_bodyid[c.geom2] == body) || (c.geom2 == geom && m->geom_bodyid[c.geom1] == body))
      return true;
  }
  return false;
}

}  // namespace

bool Grasping(const Scene& s, int body) {
  return BodyTouches(s, s.Geom("pad_l"), body) && BodyTouches(s, s.Geom("pad_r"), body);
}

bool Touching(const Scene& s, int a, int b) {
  const mjModel* m = s.model();
  const mjData* d = s.data();
  for (int i = 0; i < d->ncon; ++i) {
    const int b1 = m->geom_bodyid[d->contact[i].geom1], b2 = m->geom_bodyid[d->contact[i].geom2];
    if ((b1 == a && b2 == b) || (b1 == b && b2 == a)) return true;
  }
  return false;
}

StateView::StateView(const std::vector<double>& state) {
  for (int i = 0; i < 3; ++i) eef[i] = state.at(i);
  for (int i = 0; i < 4; ++i) eef_quat[i] = state.at(3 + i);
  opening = state.at(7);
  objects.assign(state.begin() + kObjectOffset, state.end());
}

void AppendPose(const Scene& s, int body, std::vector<double>* out) {
  const Vec3 p = s.BodyPos(body);
  const Quat q = s.BodyQuat(body);
  out->insert(out->end(), {p[0], p[1], p[2], q[1], q[2], q[3], q[0]});
}

void AppendDelta(const Vec3& a, const Vec3& b, std::vector<double>* out) {
  out->insert(out->end(), {b[0] - a[0], b[1] - a[1], b[2] - a[2]});
}

double Yaw(const Quat& q) {
  // heading of the body's x axis in the world xy plane
  const Vec3 x = Rotate(q, {1, 0, 0});
  return std::atan2(x[1], x[0]);
}

double WrapAngle(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a <= -kPi) a += 2 * kPi;
  return a;
}

double NearestQuarterYaw(double object_yaw, double current) {
  double best = object_yaw, err = 1e9;
  for (int k = -4; k <= 4; ++k) {
    const double y = object_yaw + k * kPi / 2;
    const double e = std::abs(WrapAngle(y - current));
    if (e < err) err = e, best = y;
  }
  return best;
}

}  // namespace plex::envs::panda
