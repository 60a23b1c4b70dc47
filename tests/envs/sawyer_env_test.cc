// The Sawyer-style suite: every registered task resets, steps and renders; determinism per
// seed; upright, unmirrored images; environments without cross-talk; targets' experts succeed;
// an untouched scene never reports success.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <thread>

#include "envs/registry.h"
#include "envs/rollout.h"
#include "envs/sawyer/sawyer_env.h"
#include "envs/sawyer/tasks.h"
#include "plex/core/error.h"

namespace plex::envs {
namespace {

EnvConfig Config(const std::string& task, bool render = true, int size = 32) {
  EnvConfig c;
  c.task = task;
  c.render = render;
  c.image_size = size;
  return c;
}

std::vector<std::string> AllTasks() { return ResolveTasks("sawyer"); }

std::vector<TaskListing> SawyerListing() {
  std::vector<TaskListing> out;
  for (const auto& t : ListTasks())
    if (t.suite == "sawyer") out.push_back(t);
  return out;
}

TEST(SawyerRegistry, HasAllMl50TasksInOrderWithTheSplit) {
  const auto tasks = SawyerListing();
  ASSERT_EQ(tasks.size(), 50u) << "every ML50 task must be registered";
  std::set<std::string> names;
  for (size_t i = 0; i < tasks.size(); ++i) {
    names.insert(tasks[i].name);
    EXPECT_EQ(tasks[i].split, i < 5 ? "test" : "train") << tasks[i].name;
    EXPECT_FALSE(tasks[i].description.empty()) << tasks[i].name;
  }
  EXPECT_EQ(names.size(), 50u);
  for (size_t i = 0; i < 5; ++i) EXPECT_EQ(tasks[i].name, sawyer::Ml45TestTasks()[i]);
  EXPECT_EQ(ResolveTasks("ml45-train").size(), 45u);
  EXPECT_EQ(ResolveTasks("ml45-test").size(), 5u);
}

TEST(SawyerRegistry, UnknownTaskIsAUserError) {
  EXPECT_THROW(MakeEnv(Config("no-such-task")), plex::UserError);
  EXPECT_THROW(ResolveTasks("reach,no-such-task"), plex::UserError);
  EnvConfig c = Config("reach");
  c.cameras = {"no-such-camera"};
  EXPECT_THROW(MakeEnv(c), plex::UserError);
}

// every registered task: reset, a few steps with a varied action, a rendered image with content
TEST(SawyerTasks, EveryTaskResetsStepsAndRenders) {
  for (const auto& name : AllTasks()) {
    SCOPED_TRACE(name);
    auto env = MakeEnv(Config(name));
    const auto& spec = env->spec();
    EXPECT_EQ(spec.action_dim, 4);
    EXPECT_EQ(spec.state_dim, 39);
    EXPECT_EQ(spec.proprio_dim, 8);
    EXPECT_EQ(spec.max_episode_steps, 500);
    Observation obs = env->Reset(3);
    ASSERT_EQ(obs.state.size(), 39u);
    ASSERT_EQ(obs.proprio.size(), 8u);
    ASSERT_EQ(obs.images.size(), 1u);
    EXPECT_EQ(obs.images[0].rgb.size(), 32u * 32u * 3u);
    std::set<uint8_t> values(obs.images[0].rgb.begin(), obs.images[0].rgb.end());
    EXPECT_GT(values.size(), 10u) << "the picture is (nearly) constant";
    for (int t = 0; t < 15; ++t) {
      const double s = std::sin(0.7 * t);
      StepResult r = env->Step({s, -s, 0.5 * s, t % 2 ? 1.0 : -1.0});
      for (double v : r.obs.state) ASSERT_TRUE(std::isfinite(v));
      ASSERT_FALSE(r.terminated);
    }
  }
}

// Meta-World reports success for some scenes nobody touched; ours must not
TEST(SawyerTasks, NoSuccessWhenTheSceneIsLeftUntouched) {
  for (const auto& name : AllTasks()) {
    SCOPED_TRACE(name);
    auto env = MakeEnv(Config(name, /*render=*/false));
    for (uint64_t seed : {0, 1, 2}) {
      env->Reset(seed);
      for (int t = 0; t < 60; ++t) ASSERT_FALSE(env->Step({0, 0, 0, -1}).success) << "seed " << seed << " step " << t;
    }
  }
}

TEST(SawyerTasks, TargetTaskExpertsSucceed) {
  for (const auto& name : sawyer::Ml45TestTasks()) {
    SCOPED_TRACE(name);
    auto env = MakeEnv(Config(name, /*render=*/false));
    auto expert = MakeExpert(name);
    for (uint64_t seed : {0, 1, 2}) EXPECT_TRUE(RunExpertEpisode(*env, *expert, seed, {}).success) << "seed " << seed;
  }
}

TEST(SawyerEnv, SameSeedGivesBitIdenticalObservations) {
  auto a = MakeEnv(Config("pick-place"));
  auto b = MakeEnv(Config("pick-place"));
  auto expert = MakeExpert("pick-place");
  Observation oa = a->Reset(11), ob = b->Reset(11);
  for (int t = 0; t < 40; ++t) {
    ASSERT_EQ(oa.state, ob.state) << "step " << t;
    ASSERT_EQ(oa.images[0].rgb, ob.images[0].rgb) << "step " << t;
    const auto act = expert->Act(oa);
    oa = a->Step(act).obs;
    ob = b->Step(act).obs;
  }
  EXPECT_EQ(a->SimState(), b->SimState());
  // another seed gives another episode; the same env re-seeded repeats the first
  EXPECT_NE(a->Reset(12).state, b->Reset(11).state);
  EXPECT_EQ(a->Reset(11).state, b->Reset(11).state);
}

TEST(SawyerEnv, StateLayoutHoldsPreviousFrameAndProprio) {
  auto env = MakeEnv(Config("reach", /*render=*/false));
  Observation o0 = env->Reset(0);
  // at reset the previous frame is the current one (Meta-World leaves it stale)
  for (int i = 0; i < 18; ++i) EXPECT_EQ(o0.state[18 + i], o0.state[i]);
  StepResult r = env->Step({1, 0, 0, -1});
  for (int i = 0; i < 18; ++i) EXPECT_EQ(r.obs.state[18 + i], o0.state[i]);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(r.obs.proprio[i], r.obs.state[i]);
    EXPECT_EQ(r.obs.proprio[4 + i], o0.state[i]);
  }
  EXPECT_NEAR(o0.state[3], 1.0, 1e-6) << "fingers start open";
}

// the weld drives the hand to the mocap target: 1/100 per unit action, clipped to the hand box
TEST(SawyerEnv, HandFollowsTheMocapAndStaysInItsBox) {
  auto env = MakeEnv(Config("reach", /*render=*/false));
  Observation o = env->Reset(0);
  const double x0 = o.state[0];
  for (int t = 0; t < 10; ++t) o = env->Step({1, 0, 0, -1}).obs;
  for (int t = 0; t < 20; ++t) o = env->Step({0, 0, 0, -1}).obs;
  EXPECT_NEAR(o.state[0] - x0, 0.10, 0.01) << "ten full steps move the target 10 cm";
  for (int t = 0; t < 100; ++t) o = env->Step({0, 0, 1, -1}).obs;
  EXPECT_LT(o.state[2], sawyer::TaskInfo{}.hand_high[2] + 0.01);
  // out-of-range and non-finite actions are clipped / zeroed, a wrong size is an error
  EXPECT_NO_THROW(env->Step({5, -7, NAN, 2}));
  EXPECT_THROW(env->Step({0, 0}), plex::UserError);
}

TEST(SawyerEnv, WrittenXmlIsTheCompiledScene) {
  auto env = MakeEnv(Config("door-lock", /*render=*/false));
  const auto* sawyer_env = dynamic_cast<const sawyer::SawyerEnv*>(env.get());
  ASSERT_NE(sawyer_env, nullptr);
  EXPECT_EQ(SceneXmlOf(*env), sawyer::SceneXml(sawyer_env->task()));
}

TEST(SawyerEnv, EpisodeTruncatesAtTheHorizonAndThenRefusesSteps) {
  EnvConfig c = Config("reach", false);
  c.max_episode_steps = 7;
  auto env = MakeEnv(c);
  env->Reset(0);
  for (int t = 1; t <= 7; ++t) EXPECT_EQ(env->Step({0, 0, 0, 0}).truncated, t == 7);
  EXPECT_THROW(env->Step({0, 0, 0, 0}), std::logic_error);
}

// images are upright and not mirrored: in the top view (camera x = world x, camera y =
// world y) the red goal marker of `reach` sits right of centre iff its x > 0 and in the upper
// half because its y is beyond the image centre (0.68)
TEST(SawyerEnv, ImagesAreUprightAndNotMirrored) {
  EnvConfig c = Config("reach", true, 84);
  c.cameras = {"topview"};
  auto env = MakeEnv(c);
  int checked = 0;
  for (uint64_t seed = 0; seed < 6; ++seed) {
    Observation o = env->Reset(seed);
    const double gx = o.state[36], gy = o.state[37];
    if (std::abs(gx) < 0.03) continue;
    const auto& img = o.images[0];
    double sr = 0, sc = 0;
    int n = 0;
    for (int r = 0; r < img.height; ++r)
      for (int col = 0; col < img.width; ++col) {
        const uint8_t* p = &img.rgb[3 * (r * img.width + col)];
        if (p[0] > 150 && p[1] < 60 && p[2] < 60) sr += r, sc += col, ++n;
      }
    ASSERT_GT(n, 0) << "goal marker not visible, seed " << seed;
    EXPECT_EQ(sc / n > img.width / 2.0, gx > 0) << "mirrored? seed " << seed;
    EXPECT_EQ(sr / n<img.height / 2.0, gy> 0.68) << "upside down? seed " << seed;
    ++checked;
  }
  EXPECT_GE(checked, 2);
}

// many environments in one process, on several threads: each renders exactly what it renders alone
TEST(SawyerEnv, ManyEnvironmentsOnThreadsDoNotInterfere) {
  const std::vector<std::string> names{"reach", "pick-place", "door-lock", "box-close"};
  std::vector<std::vector<uint8_t>> alone;
  for (const auto& n : names) {
    auto env = MakeEnv(Config(n));
    env->Reset(5);
    alone.push_back(env->Step({0.3, 0.2, -0.1, 1}).obs.images[0].rgb);
  }
  std::vector<std::unique_ptr<Env>> envs;
  for (const auto& n : names) envs.push_back(MakeEnv(Config(n)));
  std::vector<std::vector<uint8_t>> together(names.size());
  std::vector<std::thread> threads;
  for (size_t i = 0; i < names.size(); ++i)
    threads.emplace_back([&, i] {
      envs[i]->Reset(5);
      together[i] = envs[i]->Step({0.3, 0.2, -0.1, 1}).obs.images[0].rgb;
    });
  for (auto& t : threads) t.join();
  for (size_t i = 0; i < names.size(); ++i) EXPECT_EQ(alone[i], together[i]) << names[i];
}

TEST(Rollout, NoiseIsSeededAndChangesTheEpisode) {
  auto env = MakeEnv(Config("pick-place", false));
  auto expert = MakeExpert("pick-place");
  RolloutOptions noisy;
  noisy.noise_std = 1.0;
  std::vector<double> a1, a2, a3;
  RunExpertEpisode(*env, *expert, 4, noisy,
                   [&](const RecordedStep& s) { a1.insert(a1.end(), s.action->begin(), s.action->end()); });
  RunExpertEpisode(*env, *expert, 4, noisy,
                   [&](const RecordedStep& s) { a2.insert(a2.end(), s.action->begin(), s.action->end()); });
  RunExpertEpisode(*env, *expert, 4, {},
                   [&](const RecordedStep& s) { a3.insert(a3.end(), s.action->begin(), s.action->end()); });
  EXPECT_EQ(a1, a2);
  EXPECT_NE(a1, a3);
  for (double v : a1) EXPECT_LT(std::abs(v), 1.0);
}

}  // namespace
}  // namespace plex::envs
