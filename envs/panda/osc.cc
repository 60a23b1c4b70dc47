#include "envs/panda/osc.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace plex::envs::panda {
namespace {

using Mat3 = std::array<double, 9>;

// res = a b (row-major 3x3)
Mat3 MatMul(const Mat3& a, const Mat3& b) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) r[3 * i + j] += a[3 * i + k] * b[3 * k + j];
  return r;
}

// Compute() runs every substep: its scratch lives on the stack, sized for this many dofs.
constexpr int kMaxDofs = 16;

// Solves (A) X = B for symmetric positive definite A [n,n] and B [n,k] (A is factored in a
// copy). A tiny diagonal floor keeps near-singular poses (the arm stretched out) finite.
void SolveSpd(const mjtNum* a_in, int n, const mjtNum* b, int k, mjtNum* x) {
  mjtNum a[kMaxDofs * kMaxDofs], col[kMaxDofs], out[kMaxDofs];
  std::copy(a_in, a_in + n * n, a);
  mju_cholFactor(a, n, 1e-8);
  for (int j = 0; j < k; ++j) {
    for (int i = 0; i < n; ++i) col[i] = b[i * k + j];
    mju_cholSolve(out, a, col, n);
    for (int i = 0; i < n; ++i) x[i * k + j] = out[i];
  }
}

}  // namespace

std::array<double, 3> OrientationError(const Mat3& desired, const Mat3& current) {
  std::array<double, 3> e{0, 0, 0};
  for (int c = 0; c < 3; ++c) {
    const double rc[3] = {current[c], current[3 + c], current[6 + c]};
    const double rd[3] = {desired[c], desired[3 + c], desired[6 + c]};
    e[0] += rc[1] * rd[2] - rc[2] * rd[1];
    e[1] += rc[2] * rd[0] - rc[0] * rd[2];
    e[2] += rc[0] * rd[1] - rc[1] * rd[0];
  }
  for (auto& v : e) v *= 0.5;
  return e;
}

double RotationAngle(const Mat3& a, const Mat3& b) {
  // trace(a^T b) = 1 + 2 cos(theta)
  double tr = 0;
  for (int i = 0; i < 9; ++i) tr += a[i] * b[i];
  return std::acos(std::clamp((tr - 1) / 2, -1.0, 1.0));
}

OscPoseController::OscPoseController(const mjModel* m, int site, std::vector<int> dofs, std::vector<int> actuators,
                                     const OscConfig& config)
    : site_(site), dofs_(std::move(dofs)), actuators_(std::move(actuators)), config_(config) {
  if (dofs_.empty() || dofs_.size() > static_cast<size_t>(kMaxDofs))
    throw std::invalid_argument("OscPoseController: " + std::to_string(dofs_.size()) + " dofs (1.." +
                                std::to_string(kMaxDofs) + " supported)");
  if (dofs_.size() != actuators_.size())
    throw std::invalid_argument("OscPoseController: " + std::to_string(dofs_.size()) + " dofs but " +
                                std::to_string(actuators_.size()) + " actuators");
  posture_.assign(dofs_.size(), 0.0);
  jacp_.resize(3 * m->nv);
  jacr_.resize(3 * m->nv);
  full_m_.resize(static_cast<size_t>(m->nv) * m->nv);
}

void OscPoseController::SetGoalFromAction(const mjData* d, const double* a) {
  double u[6];
  for (int i = 0; i < 6; ++i) u[i] = std::isfinite(a[i]) ? std::clamp(a[i], -1.0, 1.0) : 0.0;
  const mjtNum* p = d->site_xpos + 3 * site_;
  for (int i = 0; i < 3; ++i) goal_pos_[i] = p[i] + u[i] * config_.max_dpos;
  Mat3 current;
  std::copy(d->site_xmat + 9 * site_, d->site_xmat + 9 * site_ + 9, current.begin());
  const double rv[3] = {u[3] * config_.max_drot, u[4] * config_.max_drot, u[5] * config_.max_drot};
  const double angle = std::sqrt(rv[0] * rv[0] + rv[1] * rv[1] + rv[2] * rv[2]);
  if (angle < 1e-12) {
    goal_mat_ = current;
    return;
  }
  mjtNum axis[3] = {rv[0] / angle, rv[1] / angle, rv[2] / angle};
  mjtNum q[4];
  mju_axisAngle2Quat(q, axis, angle);
  Mat3 delta;
  mju_quat2Mat(delta.data(), q);
  goal_mat_ = MatMul(delta, current);  // the delta is a world-frame rotation
}

void OscPoseController::SetGoal(const std::array<double, 3>& pos, const Mat3& mat) {
  goal_pos_ = pos;
  goal_mat_ = mat;
}

void OscPoseController::Compute(const mjModel* m, mjData* d) {
  const int n = static_cast<int>(dofs_.size());
  const int nv = m->nv;
  mj_jacSite(m, d, jacp_.data(), jacr_.data(), site_);
  mj_fullM(m, full_m_.data(), d->qM);
  // the arm's blocks: J [6,n], M [n,n]
  mjtNum jac[6 * kMaxDofs], mass[kMaxDofs * kMaxDofs];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < n; ++c) {
      jac[r * n + c] = jacp_[r * nv + dofs_[c]];
      jac[(3 + r) * n + c] = jacr_[r * nv + dofs_[c]];
    }
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) mass[r * n + c] = full_m_[dofs_[r] * nv + dofs_[c]];
  mjtNum qd[kMaxDofs], q[kMaxDofs];
  for (int i = 0; i < n; ++i) {
    qd[i] = d->qvel[dofs_[i]];
    q[i] = d->qpos[m->jnt_qposadr[m->dof_jntid[dofs_[i]]]];
  }

  // M^-1 J^T [n,6]
  mjtNum jt[kMaxDofs * 6], minv_jt[kMaxDofs * 6];
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < n; ++c) jt[c * 6 + r] = jac[r * n + c];
  SolveSpd(mass, n, jt, 6, minv_jt);
  // Lambda^-1 = J M^-1 J^T [6,6]
  mjtNum lam_inv[36] = {};
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c)
      for (int k = 0; k < n; ++k) lam_inv[r * 6 + c] += jac[r * n + k] * minv_jt[k * 6 + c];

  // task-space velocity and the PD wrench
  double vel[6] = {0, 0, 0, 0, 0, 0};
  for (int r = 0; r < 6; ++r)
    for (int k = 0; k < n; ++k) vel[r] += jac[r * n + k] * qd[k];
  const double kp = config_.kp, kd = 2 * std::sqrt(kp) * config_.damping_ratio;
  const mjtNum* p = d->site_xpos + 3 * site_;
  Mat3 current;
  std::copy(d->site_xmat + 9 * site_, d->site_xmat + 9 * site_ + 9, current.begin());
  const auto e_rot = OrientationError(goal_mat_, current);
  mjtNum acc_p[3], acc_r[3];
  for (int i = 0; i < 3; ++i) {
    acc_p[i] = kp * (goal_pos_[i] - p[i]) - kd * vel[i];
    acc_r[i] = kp * e_rot[i] - kd * vel[3 + i];
  }
  // decoupled task inertias (Robosuite's default): Lambda_p = (Jp M^-1 Jp^T)^-1, likewise rot
  mjtNum wrench[6];
  for (int blk = 0; blk < 2; ++blk) {
    mjtNum li[9];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) li[r * 3 + c] = lam_inv[(3 * blk + r) * 6 + 3 * blk + c];
    SolveSpd(li, 3, blk == 0 ? acc_p : acc_r, 1, wrench + 3 * blk);
  }
  double tau[kMaxDofs] = {};
  for (int k = 0; k < n; ++k)
    for (int r = 0; r < 6; ++r) tau[k] += jac[r * n + k] * wrench[r];

  // nullspace posture torques: N^T M (kp_n (q0 - q) - kd_n qd), N = I - Jbar J,
  // Jbar = M^-1 J^T Lambda (full Lambda)
  mjtNum lam_minv_jt_t[6 * kMaxDofs];  // Lambda J M^-1 = (M^-1 J^T Lambda)^T = Jbar^T [6,n]
  {
    mjtNum rhs[6 * kMaxDofs];
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < n; ++c) rhs[r * n + c] = minv_jt[c * 6 + r];  // J M^-1 [6,n]
    SolveSpd(lam_inv, 6, rhs, n, lam_minv_jt_t);
  }
  const double kpn = config_.kp_null, kdn = 2 * std::sqrt(kpn);
  double acc_n[kMaxDofs], pose_tau[kMaxDofs] = {};
  for (int i = 0; i < n; ++i) acc_n[i] = kpn * (posture_[i] - q[i]) - kdn * qd[i];
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) pose_tau[r] += mass[r * n + c] * acc_n[c];
  // N^T x = x - J^T (Jbar^T x)
  double jbar_t_x[6] = {0, 0, 0, 0, 0, 0};
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < n; ++c) jbar_t_x[r] += lam_minv_jt_t[r * n + c] * pose_tau[c];
  for (int k = 0; k < n; ++k) {
    double s = pose_tau[k];
    for (int r = 0; r < 6; ++r) s -= jac[r * n + k] * jbar_t_x[r];
    tau[k] += s;
  }

  for (int k = 0; k < n; ++k) {
    const int a = actuators_[k];
    double t = tau[k] + d->qfrc_bias[dofs_[k]];
    if (m->actuator_ctrllimited[a]) t = std::clamp(t, m->actuator_ctrlrange[2 * a], m->actuator_ctrlrange[2 * a + 1]);
    d->ctrl[a] = t;
  }
}

}  // namespace plex::envs::panda
