// The Panda-style suite: the OSC_POSE controller tracks commanded pose deltas, the observation
// layout and Robosuite key names, determinism per seed, every registered task resets, steps
// and renders, and its human-like demonstrator succeeds with demos of varied length.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "envs/panda/osc.h"
#include "envs/panda/panda_env.h"
#include "envs/panda/tasks.h"
#include "envs/registry.h"
#include "envs/rollout.h"
#include "plex/core/error.h"

namespace plex::envs {
namespace {

using panda::PandaEnv;

EnvConfig Config(const std::string& task, bool render = false, int size = 32) {
  EnvConfig c;
  c.task = task;
  c.render = render;
  c.image_size = size;
  return c;
}

std::unique_ptr<PandaEnv> MakePanda(const std::string& task, bool render = false) {
  std::unique_ptr<Env> env = MakeEnv(Config(task, render));
  auto* p = dynamic_cast<PandaEnv*>(env.get());
  EXPECT_NE(p, nullptr) << task << " is not a panda task";
  env.release();
  return std::unique_ptr<PandaEnv>(p);
}

std::array<double, 9> SiteMat(const Scene& s, int site) {
  std::array<double, 9> m;
  std::copy(s.data()->site_xmat + 9 * site, s.data()->site_xmat + 9 * site + 9, m.begin());
  return m;
}

// Holding a goal one commanded delta away (0.05 m and 0.5 rad at full scale), the end effector
// reaches it: within 5 mm and 0.03 rad after one second, and it moves the right way within
// the first control period.
TEST(PandaOsc, TracksACommandedPoseDelta) {
  auto env = MakePanda("Lift");
  env->Reset(3);
  Scene& s = env->scene();
  const int tcp = s.Site("tcp");
  const Vec3 p0 = s.SitePos(tcp);
  const auto m0 = SiteMat(s, tcp);
  const double action[6] = {0.8, -0.6, 0.5, 0.0, 0.0, 0.6};  // 4, -3, 2.5 cm; 0.3 rad about z
  env->controller().SetGoalFromAction(s.data(), action);
  const auto goal_pos = env->controller().goal_pos();
  const auto goal_mat = env->controller().goal_mat();
  EXPECT_NEAR(goal_pos[0] - p0[0], 0.04, 1e-9);
  EXPECT_NEAR(goal_pos[1] - p0[1], -0.03, 1e-9);
  EXPECT_NEAR(goal_pos[2] - p0[2], 0.025, 1e-9);
  EXPECT_NEAR(panda::RotationAngle(goal_mat, m0), 0.3, 1e-6);

  env->SimulateControlPeriod(-1);
  const Vec3 p1 = s.SitePos(tcp);
  const Vec3 want = Sub(Vec3{goal_pos[0], goal_pos[1], goal_pos[2]}, p0), got = Sub(p1, p0);
  EXPECT_GT(Dot(want, got) / (std::sqrt(Dot(want, want) * Dot(got, got)) + 1e-12), 0.9)
      << "the first period moves towards the goal";
  for (int i = 0; i < 19; ++i) env->SimulateControlPeriod(-1);  // 1 s in all
  const Vec3 p = s.SitePos(tcp);
  EXPECT_LT(Dist(p, {goal_pos[0], goal_pos[1], goal_pos[2]}), 0.005);
  EXPECT_LT(panda::RotationAngle(SiteMat(s, tcp), goal_mat), 0.03);
}

// A constant full-scale action keeps moving the arm at a bounded speed: never more than the
// 0.05 m limit per step, and steadily in the commanded direction.
TEST(PandaOsc, StepsRespectTheDeltaLimit) {
  auto env = MakePanda("Lift");
  Observation obs = env->Reset(0);
  Vec3 prev{obs.state[0], obs.state[1], obs.state[2]};
  for (int t = 0; t < 10; ++t) {
    StepResult r = env->Step({0, 1, 0, 0, 0, 0, -1});
    const Vec3 p{r.obs.state[0], r.obs.state[1], r.obs.state[2]};
    EXPECT_LE(Dist(p, prev), 0.05 + 1e-6);
    EXPECT_GT(p[1] - prev[1], t == 0 ? 0.0 : 0.003) << "step " << t;
    EXPECT_LT(std::abs(p[0] - prev[0]) + std::abs(p[2] - prev[2]), 0.01) << "step " << t;
    prev = p;
  }
}

TEST(PandaOsc, OrientationErrorIsTheRotationVector) {
  // a small rotation about z: the error is (0, 0, angle)
  const double a = 0.1;
  const std::array<double, 9> id{1, 0, 0, 0, 1, 0, 0, 0, 1};
  const std::array<double, 9> rz{std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1};
  const auto e = panda::OrientationError(rz, id);
  EXPECT_NEAR(e[0], 0, 1e-12);
  EXPECT_NEAR(e[1], 0, 1e-12);
  EXPECT_NEAR(e[2], std::sin(a), 1e-12);
  EXPECT_NEAR(panda::RotationAngle(rz, id), a, 1e-9);
}

TEST(PandaEnv, SpecObservationLayoutAndRobosuiteKeys) {
  EnvConfig c = Config("Lift", true, 32);
  auto env = MakeEnv(c);
  const EnvSpec& spec = env->spec();
  EXPECT_EQ(spec.suite, "panda");
  EXPECT_EQ(spec.action_dim, 7);
  EXPECT_EQ(spec.proprio_dim, 9);
  EXPECT_EQ(spec.max_episode_steps, 700);
  EXPECT_NEAR(spec.control_dt, 0.05, 1e-12);
  EXPECT_EQ(spec.cameras, (std::vector<std::string>{"agentview", "robot0_eye_in_hand"}));
  std::set<std::string> keys;
  for (const auto& k : spec.lowdim_keys) keys.insert(k.name);
  for (const char* k : {"robot0_eef_pos", "robot0_eef_quat", "robot0_gripper_qpos", "robot0_joint_pos", "object"})
    EXPECT_TRUE(keys.count(k)) << k;
  const Observation o = env->Reset(1);
  ASSERT_EQ(o.images.size(), 2u);
  EXPECT_EQ(o.images[1].height, 32);
  ASSERT_EQ(o.proprio.size(), 9u);
  ASSERT_EQ(static_cast<int>(o.state.size()), spec.state_dim);
  // proprio = eef pos, eef quat (x y z w), gripper qpos; the state holds the same in MuJoCo order
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(o.proprio[i], o.state[i]);
  EXPECT_DOUBLE_EQ(o.proprio[6], o.state[3]);
  EXPECT_DOUBLE_EQ(o.proprio[3], o.state[4]);
  double norm = 0;
  for (int i = 3; i < 7; ++i) norm += o.proprio[i] * o.proprio[i];
  EXPECT_NEAR(norm, 1.0, 1e-9);
  // the arm starts in Robosuite's rest pose above the table centre, gripper open and pointing down
  EXPECT_NEAR(o.state[0], -0.1, 0.06);
  EXPECT_NEAR(o.state[1], 0.0, 0.05);
  EXPECT_GT(o.state[2], 0.9);
  EXPECT_NEAR(o.proprio[7], 0.04, 0.003);
  EXPECT_NEAR(o.proprio[8], -0.04, 0.003);
  const Vec3 z = Rotate({o.state[3], o.state[4], o.state[5], o.state[6]}, {0, 0, 1});
  EXPECT_LT(z[2], -0.95) << "the gripper points down";
  // the gripper closes on +1 and opens on -1
  StepResult r;
  for (int t = 0; t < 4; ++t) r = env->Step({0, 0, 0, 0, 0, 0, 1});
  EXPECT_LT(r.obs.proprio[7], 0.005);
  for (int t = 0; t < 4; ++t) r = env->Step({0, 0, 0, 0, 0, 0, -1});
  EXPECT_GT(r.obs.proprio[7], 0.035);
}

TEST(PandaEnv, SameSeedSameEpisode) {
  auto a = MakeEnv(Config("Lift")), b = MakeEnv(Config("Lift"));
  auto ea = MakeExpert("Lift"), eb = MakeExpert("Lift");
  std::vector<double> sa, sb;
  RunExpertEpisode(*a, *ea, 7, {},
                   [&](const RecordedStep& s) { sa.insert(sa.end(), s.obs->state.begin(), s.obs->state.end()); });
  RunExpertEpisode(*b, *eb, 7, {},
                   [&](const RecordedStep& s) { sb.insert(sb.end(), s.obs->state.begin(), s.obs->state.end()); });
  EXPECT_EQ(sa, sb);
  EXPECT_NE(a->Reset(7).state, a->Reset(8).state);
}

TEST(PandaEnv, WrittenXmlIsTheCompiledScene) {
  auto env = MakePanda("Stack");
  EXPECT_EQ(SceneXmlOf(*env), panda::SceneXml(env->task()));
}

TEST(PandaEnv, BadActionsAreNamedErrors) {
  auto env = MakeEnv(Config("Lift"));
  env->Reset(0);
  EXPECT_THROW(env->Step({0, 0, 0}), plex::UserError);
  EnvConfig c = Config("Lift", true);
  c.cameras = {"corner"};
  try {
    MakeEnv(c);
    ADD_FAILURE() << "a sawyer camera on a panda task must be refused";
  } catch (const plex::UserError& e) {
    EXPECT_NE(std::string(e.what()).find("robot0_eye_in_hand"), std::string::npos) << e.what();
  }
  // non-finite commands are ignored rather than poisoning the simulation
  StepResult r = env->Step({NAN, 0, 0, 0, 0, INFINITY, 0});
  for (double v : r.obs.state) EXPECT_TRUE(std::isfinite(v));
}

// every registered task: reset, steps with a varied action, an image with content, no success
// in the untouched initial scene, and a finite state
TEST(PandaTasks, EveryTaskResetsStepsAndRenders) {
  for (const auto& name : ResolveTasks("panda")) {
    SCOPED_TRACE(name);
    auto env = MakeEnv(Config(name, true, 32));
    Observation o = env->Reset(0);
    for (int t = 0; t < 5; ++t) {
      StepResult r = env->Step({0.3 * std::sin(t), 0.2, -0.1, 0.05, 0, 0.1, t % 2 ? 1.0 : -1.0});
      EXPECT_FALSE(r.success) << "a few random steps must not solve the task";
      for (double v : r.obs.state) ASSERT_TRUE(std::isfinite(v));
      o = r.obs;
    }
    ASSERT_EQ(o.images.size(), 2u);
    std::set<uint8_t> values(o.images[0].rgb.begin(), o.images[0].rgb.end());
    EXPECT_GT(values.size(), 10u) << "agentview image has content";
  }
}

// The human-like demonstrators succeed and their demos differ in length (people vary).
TEST(PandaTasks, DemonstratorsSucceedWithVariedLengths) {
  for (const auto& name : ResolveTasks("panda")) {
    SCOPED_TRACE(name);
    auto env = MakeEnv(Config(name));
    auto expert = MakeExpert(name);
    int ok = 0;
    std::vector<int> lengths;
    for (uint64_t seed = 0; seed < 6; ++seed) {
      const auto st = RunExpertEpisode(*env, *expert, seed, {});
      ok += st.success;
      lengths.push_back(st.length);
    }
    EXPECT_GE(ok, 5) << "demonstrator success";
    const auto [lo, hi] = std::minmax_element(lengths.begin(), lengths.end());
    EXPECT_GT(*hi, *lo * 1.3) << "demo lengths spread";
  }
}

}  // namespace
}  // namespace plex::envs

namespace plex::envs {
namespace {

// Door: the latch holds the door shut against a pull until the lever is pressed down past
// about 0.26 rad; then the same pull swings it open.
TEST(PandaDoor, LatchHoldsUntilTheLeverIsPressed) {
  auto env = MakePanda("Door");
  env->Reset(2);
  Scene& s = env->scene();
  const mjModel* m = s.model();
  mjData* d = s.data();
  const int hinge = s.Joint("door_hinge"), lever = s.Joint("handle_hinge");
  const std::vector<double> still{0, 0, 0, 0, 0, 0, -1};
  d->qfrc_applied[m->jnt_dofadr[hinge]] = 3.0;  // a firm pull towards the robot (N m)
  for (int t = 0; t < 20; ++t) env->Step(still);
  EXPECT_LT(s.Qpos(hinge), 0.03) << "the latched door gives only its play";
  d->qfrc_applied[m->jnt_dofadr[lever]] = 0.12;  // not enough to lift the latch bar clear
  for (int t = 0; t < 20; ++t) env->Step(still);
  EXPECT_LT(s.Qpos(lever), 0.25);
  EXPECT_LT(s.Qpos(hinge), 0.03);
  // pressed down (people press first, then pull: a loaded latch bar binds on the catch)
  d->qfrc_applied[m->jnt_dofadr[hinge]] = 0.0;
  d->qfrc_applied[m->jnt_dofadr[lever]] = 0.4;
  for (int t = 0; t < 10; ++t) env->Step(still);
  EXPECT_GT(s.Qpos(lever), 0.3) << "the lever turns down";
  d->qfrc_applied[m->jnt_dofadr[hinge]] = 3.0;
  for (int t = 0; t < 20; ++t) env->Step(still);
  EXPECT_GT(s.Qpos(hinge), 0.3) << "the unlatched door swings open";
}

// Stack: cubeA resting on cubeB counts, cubeA beside it does not.
TEST(PandaStack, SuccessIsCubeARestingOnCubeB) {
  auto env = MakePanda("Stack");
  env->Reset(4);
  Scene& s = env->scene();
  const int joint_a = s.Joint("cubeA_joint");
  const Vec3 b = s.BodyPos(s.Body("cubeB"));
  const std::vector<double> still{0, 0, 0, 0, 0, 0, -1};
  s.SetFreePose(joint_a, {b[0] + 0.1, b[1], 0.8 + 0.02});
  mj_forward(s.model(), s.data());
  EXPECT_FALSE(env->Step(still).success) << "side by side";
  s.SetFreePose(joint_a, {b[0], b[1], b[2] + 0.025 + 0.02 + 0.001});
  mj_forward(s.model(), s.data());
  StepResult r;
  for (int t = 0; t < 5; ++t) r = env->Step(still);
  EXPECT_TRUE(r.success) << "cubeA resting on cubeB";
}

}  // namespace
}  // namespace plex::envs
