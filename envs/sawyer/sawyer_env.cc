#include "envs/sawyer/sawyer_env.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace plex::envs::sawyer {
namespace {

// Arm geometry (metres): base axis at (0, kBaseY), shoulder height, two equal links, and the
// wrist-pitch-to-fingertip drop. Chosen so the hand box is reachable with the hand pointing
// down and the elbow up.
constexpr double kBaseY = 0.05;
constexpr double kShoulderZ = 0.35;
constexpr double kLink = 0.56;
constexpr double kWristDrop = 0.18;
constexpr double kFingerTravel = 0.037;

// MuJoCo cameras look along their -z axis with x to the right and y up.
std::string LookAt(const Vec3& pos, const Vec3& target) {
  Vec3 f = Sub(target, pos);
  const double n = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  for (auto& v : f) v /= n;
  Vec3 x = {f[1] * 1.0 - f[2] * 0.0, f[2] * 0.0 - f[0] * 1.0, 0.0};  // f x up(0,0,1)
  if (std::abs(x[0]) + std::abs(x[1]) < 1e-9) x = {1, 0, 0};         // looking straight down
  const double nx = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
  for (auto& v : x) v /= nx;
  const Vec3 y = {x[1] * f[2] - x[2] * f[1], x[2] * f[0] - x[0] * f[2], x[0] * f[1] - x[1] * f[0]};  // x x f
  char buf[256];
  std::snprintf(buf, sizeof(buf), "pos=\"%.4f %.4f %.4f\" xyaxes=\"%.5f %.5f %.5f %.5f %.5f %.5f\"", pos[0], pos[1],
                pos[2], x[0], x[1], x[2], y[0], y[1], y[2]);
  return buf;
}

std::string BaseXmlHead() {
  // low tessellation, no MSAA and a small shadow map: rendering cost at 84x84 is set here
  return R"(<mujoco model="plex_sawyer">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0025" solver="Newton" cone="elliptic" iterations="30" tolerance="1e-8"/>
  <size njmax="500" nconmax="100"/>
  <visual>
    <quality shadowsize="0" offsamples="0" numslices="10" numstacks="5" numquads="1"/>
    <global offwidth="84" offheight="84" fovy="45"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
    <map znear="0.02" zfar="8"/>
  </visual>
  <default>
    <geom friction="1 0.005 0.0001" rgba="0.6 0.6 0.6 1"/>
    <joint damping="0.1" armature="0.001"/>
    <site group="0" rgba="1 0 0 1"/>
    <default class="arm">
      <geom contype="0" conaffinity="0" density="100" rgba="0.55 0.12 0.12 1"/>
      <joint damping="2" armature="0.01" limited="false"/>
    </default>
    <default class="finger">
      <geom type="box" friction="2 0.01 0.001" condim="4" density="500" rgba="0.15 0.15 0.15 1"/>
      <joint type="slide" damping="40" armature="0.01" range="0 0.037"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 0.6 2.5" dir="0 0 -1" diffuse="0.6 0.6 0.6" specular="0 0 0" castshadow="false"/>
    <geom name="floor" type="plane" pos="0 0.6 -0.75" size="2 2 0.1" rgba="0.35 0.38 0.42 1"/>
    <geom name="table" type="box" pos="0 0.65 -0.03" size="0.7 0.45 0.03" rgba="0.72 0.6 0.45 1"/>
    <geom name="table_leg" type="box" pos="0 0.65 -0.4" size="0.5 0.3 0.34" rgba="0.5 0.42 0.32 1" contype="0" conaffinity="0"/>
    <site name="goal" pos="0 0.8 0.1" size="0.018" rgba="0.9 0.1 0.1 1"/>
    <body name="mocap" mocap="true" pos="0 0.6 0.2"/>
    <body name="base" pos="0 0.05 0" childclass="arm">
      <geom type="cylinder" pos="0 0 0.0" size="0.09 0.3" rgba="0.25 0.25 0.28 1"/>
      <body name="link0" pos="0 0 0.35">
        <joint name="arm_j0" axis="0 0 1"/>
        <geom type="sphere" size="0.075"/>
        <body name="link1">
          <joint name="arm_j1" axis="1 0 0"/>
          <geom type="capsule" fromto="0 0 0 0 0.56 0" size="0.045"/>
          <body name="link2" pos="0 0.56 0">
            <joint name="arm_j2" axis="1 0 0"/>
            <geom type="capsule" fromto="0 0 0 0 0.56 0" size="0.04"/>
            <body name="link3" pos="0 0.56 0">
              <joint name="arm_j3" axis="1 0 0"/>
              <geom type="capsule" fromto="0 0 0 0 0 -0.11" size="0.035"/>
              <body name="hand" pos="0 0 -0.18">
                <joint name="arm_j4" axis="0 0 1"/>
                <site name="tcp" pos="0 0 0" size="0.005" rgba="0 0 0 0"/>
                <geom name="palm" type="box" pos="0 0 0.055" size="0.055 0.02 0.012" contype="1" conaffinity="1" rgba="0.2 0.2 0.22 1"/>
                <body name="finger_l" pos="-0.045 0 0.02" childclass="finger">
                  <joint name="finger_l" axis="1 0 0"/>
                  <geom name="pad_l" size="0.008 0.012 0.025"/>
                </body>
                <body name="finger_r" pos="0.045 0 0.02" childclass="finger">
                  <joint name="finger_r" axis="-1 0 0"/>
                  <geom name="pad_r" size="0.008 0.012 0.025"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
)";
}

std::string BaseXmlCameras() {
  std::string s;
  s += "    <camera name=\"corner\" " + LookAt({-0.62, 1.3, 0.62}, {0.02, 0.7, 0.06}) + "/>\n";
  s += "    <camera name=\"topview\" pos=\"0 0.68 1.45\" xyaxes=\"1 0 0 0 1 0\"/>\n";
  s += "    <camera name=\"behind\" " + LookAt({0.0, -0.35, 0.95}, {0.0, 0.7, 0.0}) + "/>\n";
  s += "    <camera name=\"side\" " + LookAt({1.1, 0.65, 0.55}, {0.0, 0.68, 0.05}) + "/>\n";
  return s;
}

std::string BaseXmlTail() {
  return R"(  <equality>
    <weld name="hand_weld" body1="mocap" body2="hand" solref="0.02 1"/>
  </equality>
  <actuator>
    <motor name="grip_l" joint="finger_l" gear="10" ctrlrange="-1 1"/>
    <motor name="grip_r" joint="finger_r" gear="10" ctrlrange="-1 1"/>
  </actuator>
)";
}

double Clip(double v, double lo, double hi) { return std::min(hi, std::max(lo, v)); }

}  // namespace

const std::vector<std::string>& CameraNames() {
  static const std::vector<std::string> names{"corner", "topview", "behind", "side"};
  return names;
}

std::string SceneXml(const Task& task) { return TaskSceneXml(BaseXmlHead() + BaseXmlCameras(), task, BaseXmlTail()); }

SawyerEnv::SawyerEnv(std::unique_ptr<Task> task, const EnvConfig& config)
    : MujocoEnv("sawyer", config), task_(std::move(task)), info_(task_->Info()) {
  Build(SceneXml(*task_));
  mjModel* m = model();
  mocap_ = m->body_mocapid[scene().Body("mocap")];
  weld_ = RequireId(m, mjOBJ_EQUALITY, "hand_weld", label());
  tcp_site_ = scene().Site("tcp");
  for (int i = 0; i < 5; ++i) arm_qpos_[i] = m->jnt_qposadr[scene().Joint("arm_j" + std::to_string(i))];
  finger_act_[0] = RequireId(m, mjOBJ_ACTUATOR, "grip_l", label());
  finger_act_[1] = RequireId(m, mjOBJ_ACTUATOR, "grip_r", label());
  // MuJoCo 2.2 weld data: anchor[0:3], relpos[3:6], relquat[6:10], torquescale[10]. The hand
  // frame coincides with the mocap frame.
  mjtNum* eq = m->eq_data + weld_ * mjNEQDATA;
  for (int i = 0; i < 6; ++i) eq[i] = 0;
  eq[6] = 1, eq[7] = eq[8] = eq[9] = 0;
  eq[10] = 1;

  Layout layout;
  layout.action_dim = kActionDim;
  layout.state_dim = kStateDim;
  layout.proprio_dim = kProprioDim;
  layout.max_episode_steps = kMaxSteps;
  layout.control_dt = m->opt.timestep * kFrameSkip;
  layout.default_cameras = {"corner"};
  layout.known_cameras = CameraNames();
  Finish(layout);
}

SawyerEnv::~SawyerEnv() = default;

void SawyerEnv::SetArmForHand(const Vec3& tcp) {
  // analytic IK for the hand pointing down: base yaw, then a planar 2-link problem to the
  // wrist-pitch joint, the wrist pitch keeps the hand vertical and the wrist roll undoes the yaw
  const double x = tcp[0], y = tcp[1] - kBaseY;
  const double yaw = std::atan2(-x, y);
  const double r = std::sqrt(x * x + y * y);
  const double wz = tcp[2] + kWristDrop - kShoulderZ;
  const double d2 = r * r + wz * wz;
  const double c2 = Clip((d2 - 2 * kLink * kLink) / (2 * kLink * kLink), -1.0, 1.0);
  const double q2 = -std::acos(c2);  // elbow up
  const double q1 = std::atan2(wz, r) - std::atan2(kLink * std::sin(q2), kLink + kLink * std::cos(q2));
  mjtNum* qpos = data()->qpos;
  qpos[arm_qpos_[0]] = yaw;
  qpos[arm_qpos_[1]] = q1;
  qpos[arm_qpos_[2]] = q2;
  qpos[arm_qpos_[3]] = -(q1 + q2);
  qpos[arm_qpos_[4]] = -yaw;
}

void SawyerEnv::SimulateFrames(const std::array<double, 3>& mocap, double grip) {
  mjData* d = data();
  mjtNum* mp = d->mocap_pos + 3 * mocap_;
  for (int i = 0; i < 3; ++i) mp[i] = mocap[i];
  mjtNum* mq = d->mocap_quat + 4 * mocap_;
  mq[0] = 1, mq[1] = mq[2] = mq[3] = 0;
  d->ctrl[finger_act_[0]] = grip;
  d->ctrl[finger_act_[1]] = grip;
  for (int i = 0; i < kFrameSkip; ++i) mj_step(model(), d);
}

void SawyerEnv::ResetArm(Rng&) { SetArmForHand(info_.hand_init); }

void SawyerEnv::Settle() {
  // hand settling: hold the mocap at the start pose with the gripper open (objects settle too)
  for (int i = 0; i < kSettleSteps; ++i) SimulateFrames(info_.hand_init, -1.0);
  // the previous frame starts as the current one (Meta-World leaves it stale)
  have_prev_ = false;
}

void SawyerEnv::Act(const std::vector<double>& action) {
  std::array<double, 4> a;
  for (int i = 0; i < 4; ++i) a[i] = std::isfinite(action[i]) ? Clip(action[i], -1.0, 1.0) : 0.0;
  const mjtNum* mp = data()->mocap_pos + 3 * mocap_;
  std::array<double, 3> target;
  for (int i = 0; i < 3; ++i) target[i] = Clip(mp[i] + a[i] / 100.0, info_.hand_low[i], info_.hand_high[i]);
  SimulateFrames(target, a[3]);
}

void SawyerEnv::ObserveLowDim(Observation* obs) {
  obs->state.assign(kStateDim, 0.0);
  const Vec3 hand = scene().Hand();
  const double opening = scene().Opening();
  const ObjectState o = task_->Objects(scene());
  const Vec3 goal = task_->Goal(scene());
  double* s = obs->state.data();
  for (int i = 0; i < 3; ++i) s[i] = hand[i];
  s[3] = opening;
  for (int i = 0; i < 3; ++i) s[4 + i] = o.pos1[i];
  for (int i = 0; i < 4; ++i) s[7 + i] = o.quat1[i];
  for (int i = 0; i < 3; ++i) s[11 + i] = o.pos2[i];
  for (int i = 0; i < 4; ++i) s[14 + i] = o.quat2[i];
  for (int i = 0; i < 3; ++i) s[36 + i] = goal[i];
  if (!have_prev_) std::copy(s, s + 18, prev_.begin());
  have_prev_ = true;
  for (int i = 0; i < 18; ++i) s[18 + i] = prev_[i];
  obs->proprio = {hand[0], hand[1], hand[2], opening, prev_[0], prev_[1], prev_[2], prev_[3]};
  std::copy(s, s + 18, prev_.begin());
}

}  // namespace plex::envs::sawyer
