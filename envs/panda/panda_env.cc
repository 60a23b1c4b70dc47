#include "envs/panda/panda_env.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace plex::envs::panda {
namespace {

// Objects settle for this many control periods after a reset, the arm holding its pose.
constexpr int kSettlePeriods = 4;
// Robosuite's default initialisation noise: uniform +-0.02 rad on every arm joint.
constexpr double kInitNoise = 0.02;

std::string BaseXmlHead(const TaskInfo& info) {
  // low tessellation, no MSAA, no shadow map: rendering cost at 84x84 is set here
  std::string xml = R"(<mujoco model="plex_panda">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" solver="Newton" cone="elliptic" iterations="30" tolerance="1e-8" impratio="2"/>
  <size njmax="800" nconmax="200"/>
  <visual>
    <quality shadowsize="0" offsamples="0" numslices="12" numstacks="6" numquads="1"/>
    <global offwidth="84" offheight="84" fovy="45"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
    <map znear="0.01" zfar="10"/>
  </visual>
  <default>
    <geom friction="1 0.005 0.0001" rgba="0.6 0.6 0.6 1"/>
    <site group="0" rgba="1 0 0 1"/>
    <default class="link">
      <geom type="capsule" contype="0" conaffinity="0" rgba="0.92 0.92 0.92 1"/>
      <joint type="hinge" axis="0 0 1" damping="0.1" armature="0.1"/>
    </default>
    <default class="finger">
      <geom type="box" friction="2 0.05 0.001" condim="4" mass="0.05" rgba="0.15 0.15 0.15 1"/>
      <joint type="slide" axis="0 1 0" damping="20" armature="0.1"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" diffuse="0.6 0.6 0.6" specular="0 0 0" castshadow="false"/>
    <geom name="floor" type="plane" pos="0 0 0" size="3 3 0.1" rgba="0.35 0.38 0.42 1"/>
    <site name="goal" pos="0 0 -1" size="0.01" rgba="0 0 0 0"/>
    <camera name="agentview" pos="0.5 0 1.35" quat="0.653 0.271 0.271 0.653"/>
    <camera name="frontview" pos="1.6 0 1.45" quat="0.56 0.43 0.43 0.56"/>
    <camera name="birdview" pos="-0.2 0 3.0" quat="0.7071 0 0 0.7071"/>
)";
  if (info.table) {
    const double top = info.table_top;
    xml += Fmt(R"(    <geom name="table" type="box" pos="0 0 %.4f" size="%.4f %.4f 0.025" rgba="0.72 0.6 0.45 1"/>
    <geom name="table_legs" type="box" pos="0 0 %.4f" size="%.4f %.4f %.4f" rgba="0.5 0.42 0.32 1" contype="0" conaffinity="0"/>
)",
               top - 0.025, info.table_half_x, info.table_half_y, (top - 0.05) / 2, info.table_half_x - 0.05,
               info.table_half_y - 0.05, (top - 0.05) / 2);
  }
  // Panda kinematics (Franka's published frames, as Robosuite's model), visual capsules with the
  // links' masses; only the hand and fingers collide.
  xml += R"(    <body name="pedestal" pos="-0.56 0 0">
      <geom type="cylinder" pos="0 0 0.456" size="0.09 0.456" rgba="0.25 0.25 0.28 1" contype="0" conaffinity="0"/>
    </body>
    <body name="link0" pos="-0.56 0 0.912" childclass="link">
      <geom fromto="0 0 0.0 0 0 0.2" size="0.07" mass="3"/>
      <body name="link1" pos="0 0 0.333">
        <joint name="joint1" range="-2.8973 2.8973"/>
        <geom fromto="0 0 -0.13 0 0 0" size="0.065" mass="4.97"/>
        <body name="link2" quat="0.707107 -0.707107 0 0">
          <joint name="joint2" range="-1.7628 1.7628"/>
          <geom fromto="0 0 0 0 -0.25 0" size="0.065" mass="0.65"/>
          <body name="link3" pos="0 -0.316 0" quat="0.707107 0.707107 0 0">
            <joint name="joint3" range="-2.8973 2.8973"/>
            <geom fromto="0 0 -0.08 0.0825 0 0" size="0.058" mass="3.23"/>
            <body name="link4" pos="0.0825 0 0" quat="0.707107 0.707107 0 0">
              <joint name="joint4" range="-3.0718 -0.0698"/>
              <geom fromto="0 0 0 -0.0825 0.3 0" size="0.055" mass="3.59"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="0.707107 -0.707107 0 0">
                <joint name="joint5" range="-2.8973 2.8973"/>
                <geom type="sphere" size="0.055" mass="1.23"/>
                <body name="link6" quat="0.707107 0.707107 0 0">
                  <joint name="joint6" range="-0.0175 3.7525" damping="0.01"/>
                  <geom fromto="0 0 0 0.088 0 0" size="0.048" mass="1.67"/>
                  <body name="link7" pos="0.088 0 0" quat="0.707107 0.707107 0 0">
                    <joint name="joint7" range="-2.8973 2.8973" damping="0.01"/>
                    <geom fromto="0 0 0 0 0 0.1" size="0.042" mass="0.74"/>
                    <body name="hand" pos="0 0 0.107" quat="0.92388 0 0 -0.382683">
                      <camera name="robot0_eye_in_hand" pos="0.065 0 0.03" quat="0 0.707108 0.707108 0" fovy="75"/>
                      <geom name="palm" type="box" pos="0 0 0.035" size="0.02 0.095 0.03" mass="0.73" rgba="0.9 0.9 0.9 1" contype="1" conaffinity="1"/>
                      <site name="tcp" pos="0 0 0.1" size="0.005" rgba="0 0 0 0"/>
                      <body name="finger_l" pos="0 0 0.065" childclass="finger">
                        <joint name="finger_l" range="0 0.04"/>
                        <geom name="pad_l" pos="0 0.005 0.025" size="0.01 0.005 0.025"/>
                      </body>
                      <body name="finger_r" pos="0 0 0.065" childclass="finger">
                        <joint name="finger_r" range="-0.04 0"/>
                        <geom name="pad_r" pos="0 -0.005 0.025" size="0.01 0.005 0.025"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
)";
  return xml;
}

std::string BaseXmlTail() {
  return R"(  <contact>
    <exclude body1="finger_l" body2="finger_r"/>
  </contact>
  <actuator>
    <motor name="torq_j1" joint="joint1" ctrlrange="-87 87"/>
    <motor name="torq_j2" joint="joint2" ctrlrange="-87 87"/>
    <motor name="torq_j3" joint="joint3" ctrlrange="-87 87"/>
    <motor name="torq_j4" joint="joint4" ctrlrange="-87 87"/>
    <motor name="torq_j5" joint="joint5" ctrlrange="-12 12"/>
    <motor name="torq_j6" joint="joint6" ctrlrange="-12 12"/>
    <motor name="torq_j7" joint="joint7" ctrlrange="-12 12"/>
    <position name="grip_l" joint="finger_l" kp="1000" ctrlrange="0 0.04" forcerange="-20 20"/>
    <position name="grip_r" joint="finger_r" kp="1000" ctrlrange="-0.04 0" forcerange="-20 20"/>
  </actuator>
)";
}

}  // namespace

const std::vector<double>& InitQpos() {
  static const std::vector<double> q{0.0, kPi / 16, 0.0, -kPi / 2 - kPi / 3, 0.0, kPi - 0.2, kPi / 4};
  return q;
}

const std::vector<std::string>& CameraNames() {
  static const std::vector<std::string> names{"agentview", "robot0_eye_in_hand", "frontview", "birdview"};
  return names;
}

std::string SceneXml(const Task& task) { return TaskSceneXml(BaseXmlHead(task.Info()), task, BaseXmlTail()); }

PandaEnv::PandaEnv(std::unique_ptr<Task> task, const EnvConfig& config)
    : MujocoEnv("panda", config), task_(std::move(task)) {
  Build(SceneXml(*task_), FingerRange{kFingerRange, 0.0}, FingerRange{-kFingerRange, 0.0});
  mjModel* m = model();
  tcp_site_ = scene().Site("tcp");
  std::vector<int> actuators;
  for (int i = 0; i < kArmDofs; ++i) {
    const int j = scene().Joint("joint" + std::to_string(i + 1));
    arm_qpos_.push_back(m->jnt_qposadr[j]);
    arm_dofs_.push_back(m->jnt_dofadr[j]);
    actuators.push_back(RequireId(m, mjOBJ_ACTUATOR, "torq_j" + std::to_string(i + 1), label()));
  }
  finger_act_[0] = RequireId(m, mjOBJ_ACTUATOR, "grip_l", label());
  finger_act_[1] = RequireId(m, mjOBJ_ACTUATOR, "grip_r", label());
  finger_qpos_[0] = m->jnt_qposadr[scene().Joint("finger_l")];
  finger_qpos_[1] = m->jnt_qposadr[scene().Joint("finger_r")];
  osc_ = std::make_unique<OscPoseController>(m, tcp_site_, arm_dofs_, actuators);
  osc_->SetPosture(InitQpos());

  Layout layout;
  layout.action_dim = kActionDim;
  layout.state_dim = kObjectOffset + task_->ObjectDim();
  layout.proprio_dim = kProprioDim;
  layout.max_episode_steps = task_->Info().horizon;
  layout.control_dt = kTimestep * kSubsteps;
  layout.default_cameras = {"agentview", "robot0_eye_in_hand"};
  layout.known_cameras = CameraNames();
  layout.lowdim_keys = {{"robot0_eef_pos", "proprio", 0, 3},
                        {"robot0_eef_quat", "proprio", 3, 4},
                        {"robot0_gripper_qpos", "proprio", 7, 2},
                        {"robot0_joint_pos", "state", 10, kArmDofs},
                        {"object", "state", kObjectOffset, task_->ObjectDim()}};
  Finish(layout);
}

PandaEnv::~PandaEnv() = default;

void PandaEnv::SimulateControlPeriod(double grip) {
  mjModel* m = model();
  mjData* d = data();
  const double sign = grip > 0 ? 1.0 : (grip < 0 ? -1.0 : 0.0);
  for (int i = 0; i < kSubsteps; ++i) {
    closedness_ = std::clamp(closedness_ + 0.2 * sign, -1.0, 1.0);
    d->ctrl[finger_act_[0]] = kFingerRange / 2 * (1 - closedness_);
    d->ctrl[finger_act_[1]] = -kFingerRange / 2 * (1 - closedness_);
    mj_step1(m, d);  // kinematics, mass matrix and bias forces of the current state
    osc_->Compute(m, d);
    mj_step2(m, d);
  }
  mj_forward(m, d);  // observations and the next goal see the state after the period
}

void PandaEnv::ResetArm(Rng& rng) {
  mjData* d = data();
  for (int i = 0; i < kArmDofs; ++i) d->qpos[arm_qpos_[i]] = InitQpos()[i] + rng.Uniform(-kInitNoise, kInitNoise);
  d->qpos[finger_qpos_[0]] = kFingerRange;
  d->qpos[finger_qpos_[1]] = -kFingerRange;
  closedness_ = -1;
}

void PandaEnv::Settle() {
  const mjData* d = data();
  // objects settle while the arm holds its initial pose with the gripper open
  const Vec3 p = scene().SitePos(tcp_site_);
  std::array<double, 9> mat;
  std::copy(d->site_xmat + 9 * tcp_site_, d->site_xmat + 9 * tcp_site_ + 9, mat.begin());
  osc_->SetGoal(p, mat);
  for (int i = 0; i < kSettlePeriods; ++i) SimulateControlPeriod(-1.0);
  // the eef quaternion's sign: the largest component positive at reset, continuous afterwards
  mjtNum q[4];
  mju_mat2Quat(q, d->site_xmat + 9 * tcp_site_);
  int big = 0;
  for (int i = 1; i < 4; ++i)
    if (std::abs(q[i]) > std::abs(q[big])) big = i;
  const double s = q[big] < 0 ? -1.0 : 1.0;
  last_quat_ = {s * q[0], s * q[1], s * q[2], s * q[3]};
}

void PandaEnv::Act(const std::vector<double>& action) {
  osc_->SetGoalFromAction(data(), action.data());
  SimulateControlPeriod(std::isfinite(action[6]) ? action[6] : 0.0);
}

void PandaEnv::ObserveLowDim(Observation* obs) {
  const mjData* d = data();
  obs->state.assign(spec().state_dim, 0.0);
  double* s = obs->state.data();
  const Vec3 eef = scene().SitePos(tcp_site_);
  mjtNum q[4];
  mju_mat2Quat(q, d->site_xmat + 9 * tcp_site_);
  if (q[0] * last_quat_[0] + q[1] * last_quat_[1] + q[2] * last_quat_[2] + q[3] * last_quat_[3] < 0)
    for (auto& v : q) v = -v;
  last_quat_ = {q[0], q[1], q[2], q[3]};
  for (int i = 0; i < 3; ++i) s[i] = eef[i];
  for (int i = 0; i < 4; ++i) s[3 + i] = q[i];
  s[7] = scene().Opening();
  s[8] = d->qpos[finger_qpos_[0]];
  s[9] = d->qpos[finger_qpos_[1]];
  for (int i = 0; i < kArmDofs; ++i) s[10 + i] = d->qpos[arm_qpos_[i]];
  const std::vector<double> objects = task_->Objects(scene());
  if (static_cast<int>(objects.size()) != task_->ObjectDim())
    throw std::logic_error(label() + ": Objects() gave " + std::to_string(objects.size()) +
                           " values, ObjectDim() says " + std::to_string(task_->ObjectDim()));
  std::copy(objects.begin(), objects.end(), s + kObjectOffset);
  // proprio as Robosuite stores it: eef_pos, eef_quat (x, y, z, w), gripper_qpos
  obs->proprio = {eef[0], eef[1], eef[2], q[1], q[2], q[3], q[0], s[8], s[9]};
}

}  // namespace plex::envs::panda
