#include "envs/core/scene.h"

#include <algorithm>

#include "envs/core/mujoco_util.h"

namespace plex::envs {

Scene::Scene(mjModel* m, mjData* d, std::string label, FingerRange left, FingerRange right)
    : m_(m), d_(d), label_(std::move(label)), range_l_(left), range_r_(right) {
  tcp_ = Site("tcp");
  finger_l_ = Joint("finger_l");
  finger_r_ = Joint("finger_r");
  goal_ = Site("goal");
}

int Scene::Body(const std::string& name) const { return RequireId(m_, mjOBJ_BODY, name, label_); }
int Scene::Site(const std::string& name) const { return RequireId(m_, mjOBJ_SITE, name, label_); }
int Scene::Joint(const std::string& name) const { return RequireId(m_, mjOBJ_JOINT, name, label_); }
int Scene::Geom(const std::string& name) const { return RequireId(m_, mjOBJ_GEOM, name, label_); }

Vec3 Scene::BodyPos(int b) const { return {d_->xpos[3 * b], d_->xpos[3 * b + 1], d_->xpos[3 * b + 2]}; }
Quat Scene::BodyQuat(int b) const {
  return {d_->xquat[4 * b], d_->xquat[4 * b + 1], d_->xquat[4 * b + 2], d_->xquat[4 * b + 3]};
}
Vec3 Scene::SitePos(int s) const { return {d_->site_xpos[3 * s], d_->site_xpos[3 * s + 1], d_->site_xpos[3 * s + 2]}; }
Vec3 Scene::GeomPos(int g) const { return {d_->geom_xpos[3 * g], d_->geom_xpos[3 * g + 1], d_->geom_xpos[3 * g + 2]}; }

void Scene::SetBodyPos(int b, const Vec3& p) { std::copy(p.begin(), p.end(), m_->body_pos + 3 * b); }
void Scene::SetBodyQuat(int b, const Quat& q) { std::copy(q.begin(), q.end(), m_->body_quat + 4 * b); }
void Scene::SetSitePos(int s, const Vec3& p) { std::copy(p.begin(), p.end(), m_->site_pos + 3 * s); }

void Scene::SetFreePose(int j, const Vec3& p, const Quat& q) {
  mjtNum* qpos = d_->qpos + m_->jnt_qposadr[j];
  std::copy(p.begin(), p.end(), qpos);
  std::copy(q.begin(), q.end(), qpos + 3);
  mjtNum* qvel = d_->qvel + m_->jnt_dofadr[j];
  std::fill(qvel, qvel + 6, 0.0);
}

Vec3 Scene::FreePos(int j) const {
  const mjtNum* qpos = d_->qpos + m_->jnt_qposadr[j];
  return {qpos[0], qpos[1], qpos[2]};
}

double Scene::Qpos(int j) const { return d_->qpos[m_->jnt_qposadr[j]]; }
void Scene::SetQpos(int j, double v) {
  d_->qpos[m_->jnt_qposadr[j]] = v;
  d_->qvel[m_->jnt_dofadr[j]] = 0;
}

Vec3 Scene::Hand() const { return SitePos(tcp_); }

double Scene::Opening() const {
  const double l = (Qpos(finger_l_) - range_l_.closed) / (range_l_.open - range_l_.closed);
  const double r = (Qpos(finger_r_) - range_r_.closed) / (range_r_.open - range_r_.closed);
  return std::clamp(0.5 * (l + r), 0.0, 1.0);
}

void Scene::SetGoalMarker(const Vec3& p) { SetSitePos(goal_, p); }

}  // namespace plex::envs
