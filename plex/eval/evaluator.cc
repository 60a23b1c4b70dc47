#include "plex/eval/evaluator.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

#include "datasets/io/robomimic.h"
#include "envs/core/rng.h"
#include "envs/registry.h"
#include "envs/rollout.h"
#include "envs/video.h"
#include "plex/core/csv.h"
#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/deploy/controller.h"
#include "plex/distributed/group.h"
#include "plex/models/policy.h"

namespace plex::eval {
namespace {

// `threads` threads (the caller is thread 0) that each run f(thread) once per Run. Env slot i
// is only ever built, stepped, rendered and destroyed by thread i % threads: an OSMesa
// context stays bound to the last thread that used it, and binding it on another thread
// while that one binds a new context races inside Mesa. The first exception is rethrown on
// the caller.
class ThreadTeam {
 public:
  explicit ThreadTeam(int threads) : size_(threads) {
    for (int t = 1; t < threads; ++t) workers_.emplace_back([this, t] { Work(t); });
  }
  ~ThreadTeam() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& w : workers_) w.join();
  }
  int size() const { return size_; }

  void Run(const std::function<void(int)>& f) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      f_ = &f;
      busy_ = static_cast<int>(workers_.size());
      error_ = nullptr;
      ++generation_;
    }
    wake_.notify_all();
    Call(0);
    std::unique_lock<std::mutex> lock(mu_);
    done_.wait(lock, [&] { return busy_ == 0; });
    f_ = nullptr;
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void Call(int t) {
    try {
      (*f_)(t);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mu_);
      if (!error_) error_ = std::current_exception();
    }
  }
  void Work(int t) {
    uint64_t seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mu_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
      }
      Call(t);
      {
        std::lock_guard<std::mutex> lock(mu_);
        --busy_;
      }
      done_.notify_one();
    }
  }

  int size_;
  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable wake_, done_;
  const std::function<void(int)>* f_ = nullptr;
  int busy_ = 0;
  uint64_t generation_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

// Runs f(i) for each i in `items` whose owner (i % team.size()) is the calling thread.
void ForOwned(ThreadTeam& team, const std::vector<int>& items, const std::function<void(int)>& f) {
  team.Run([&](int t) {
    for (int i : items)
      if (i % team.size() == t) f(i);
  });
}

envs::EnvConfig MakeEnvConfig(const models::ModelConfig& mc, const EvalConfig& c) {
  envs::EnvConfig e;
  e.task = c.task;
  e.max_episode_steps = c.max_steps;
  if (mc.obs.kind == "image") {
    e.render = true;
    e.image_size = mc.obs.image.image_size;
    e.cameras = mc.obs.image.cameras;
  } else {
    e.render = false;  // low-dim models read the state; videos use Render()
  }
  return e;
}

struct Goals {
  std::vector<envs::Observation> obs;
  int fallbacks = 0;
};

// goal_source expert: the observation returned by the first step whose success flag is set,
// in a noise-free expert episode with seed goal_seed + j (its last observation if it never
// succeeds), at the suite's horizon whatever max_steps says. Goal j is run by thread
// j % threads, each with its own env.
Goals ExpertGoals(const EvalConfig& c, envs::EnvConfig env_config, ThreadTeam& team) {
  Goals g;
  g.obs.resize(c.goal_demos_count);
  std::vector<int> fell_back(c.goal_demos_count, 0);
  env_config.max_episode_steps = 0;
  const int E = std::min(team.size(), c.goal_demos_count);
  team.Run([&](int s) {
    if (s >= E) return;
    auto env = envs::MakeEnv(env_config);  // built, used and destroyed on this thread
    auto expert = envs::MakeExpert(c.task);
    envs::RolloutOptions opt;
    opt.noise_std = 0;
    opt.stop_after_success = 1;  // the goal frame is all we need
    for (int j = s; j < c.goal_demos_count; j += E) {
      bool found = false;
      envs::Observation last;
      envs::RunExpertEpisode(*env, *expert, c.goal_seed + j, opt, [&](const envs::RecordedStep& st) {
        if (found) return;
        if (st.result->success) {
          g.obs[j] = st.result->obs;
          found = true;
        } else {
          last = st.result->obs;
        }
      });
      if (!found) {
        g.obs[j] = std::move(last);
        fell_back[j] = 1;
      }
    }
  });
  for (int f : fell_back) g.fallbacks += f;
  return g;
}

// goal_source demos: frame k of demo goal_demos_first + j, k = the first step whose
// `successes` flag is set (the training sampler's first-success frame; the last frame if none).
Goals DemoGoals(const EvalConfig& c, const models::ModelConfig& mc) {
  datasets::RobomimicReader reader(c.goal_demos);
  if (reader.size() < static_cast<size_t>(c.goal_demos_first + c.goal_demos_count))
    throw UserError(c.goal_demos + ": " + std::to_string(reader.size()) +
                    " demos, goal_demos_first + goal_demos_count asks for " +
                    std::to_string(c.goal_demos_first + c.goal_demos_count));
  datasets::ReadOptions ro;
  ro.require_actions = false;
  const bool image = mc.obs.kind == "image";
  if (image) {
    for (const auto& cam : mc.obs.image.cameras) ro.image_keys.push_back(cam + "_image");
  } else {
    ro.lowdim_keys = {"state"};
  }
  Goals g;
  for (int j = 0; j < c.goal_demos_count; ++j) {
    const datasets::Episode e = reader.Read(c.goal_demos_first + j, ro);
    const std::string where = c.goal_demos + ": " + e.name;
    if (e.successes.empty()) throw UserError(where + ": no 'successes' key (needed for goal_source: demos)");
    int64_t k = e.length - 1;
    auto it = std::find(e.successes.begin(), e.successes.end(), 1);
    if (it != e.successes.end()) {
      k = it - e.successes.begin();
    } else {
      ++g.fallbacks;
    }
    envs::Observation o;
    if (image) {
      for (const auto& key : ro.image_keys) {
        const auto& seq = e.images.at(key);
        if (seq.height != mc.obs.image.image_size || seq.width != mc.obs.image.image_size)
          throw UserError(where + ": obs/" + key + " frames are " + std::to_string(seq.height) + "x" +
                          std::to_string(seq.width) + ", the model expects " + std::to_string(mc.obs.image.image_size) +
                          "x" + std::to_string(mc.obs.image.image_size));
        envs::Image img;
        img.height = static_cast<int>(seq.height);
        img.width = static_cast<int>(seq.width);
        const auto* first = seq.data.data() + k * seq.frame_bytes();
        img.rgb.assign(first, first + seq.frame_bytes());
        o.images.push_back(std::move(img));
      }
    } else {
      const auto& st = e.lowdim.at("state");
      o.state.assign(st.data.begin() + k * st.dim, st.data.begin() + (k + 1) * st.dim);
    }
    g.obs.push_back(std::move(o));
  }
  return g;
}

std::string VideoName(const EvalConfig& c, int episode, bool success) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "-ep%03d-%s.mp4", episode, success ? "success" : "failure");
  return c.video_dir + "/" + c.task + buf;
}

}  // namespace

void EvalConfig::Check(ConfigChecker* c) const {
  for (size_t i = 0; i < video_episodes.size(); ++i)
    c->Expect(video_episodes[i] >= 0 && video_episodes[i] < episodes, "video_episodes[" + std::to_string(i) + "]",
              "must be in [0, episodes=" + std::to_string(episodes) + "), got " + std::to_string(video_episodes[i]));
  c->Expect(target_return_draw != "uniform" || target_return_low <= target_return_high, "target_return_high",
            "must be >= target_return_low=" + ConfigNumber(target_return_low) +
                " when target_return_draw = uniform, got " + ConfigNumber(target_return_high));
}

void EvalConfig::Validate(const std::string& where) const { CheckConfig(*this, where, "eval"); }

double EpisodeTargetReturn(const EvalConfig& c, uint64_t episode_seed) {
  if (c.target_return_draw != "uniform") return c.target_return;
  // its own stream (not the env's, which the same seed starts): one draw per episode
  envs::Rng rng(episode_seed ^ 0x7A26E7E7ull);
  return c.target_return_low + rng.Uniform() * (c.target_return_high - c.target_return_low);
}

namespace {

// The success rate and env steps of r.episodes (not empty).
void Tally(EvalResult* r) {
  int successes = 0;
  r->env_steps = 0;
  for (const auto& e : r->episodes) {
    successes += e.success;
    r->env_steps += e.length;
  }
  r->success_rate = static_cast<double>(successes) / r->episodes.size();
}

// Runs the episodes `mine` (ascending) of the config; out.episodes holds them in that order.
EvalResult RunEpisodes(const std::shared_ptr<models::PolicyImpl>& model, const EvalConfig& c,
                       const std::vector<int>& mine) {
  if (!model) throw UserError("eval: no model");
  EvalResult out;
  out.task = c.task;
  if (mine.empty()) return out;
  const auto& mc = model->config();
  const envs::EnvConfig env_config = MakeEnvConfig(mc, c);
  const int E = std::min<int>(c.num_envs, static_cast<int>(mine.size()));
  std::vector<int> all_slots(E);
  for (int i = 0; i < E; ++i) all_slots[i] = i;
  ThreadTeam team(std::min(c.threads, E));
  // each env is built, used and destroyed by the thread that owns its slot (its GL context
  // is bound there); `destroy` runs before the team joins
  std::vector<std::unique_ptr<envs::Env>> envs(E);
  struct DestroyOnOwners {
    ThreadTeam& team;
    std::vector<std::unique_ptr<envs::Env>>& envs;
    const std::vector<int>& slots;
    ~DestroyOnOwners() {
      try {
        ForOwned(team, slots, [&](int i) { envs[i].reset(); });
      } catch (...) {}
    }
  } destroy{team, envs, all_slots};
  ForOwned(team, all_slots, [&](int i) { envs[i] = envs::MakeEnv(env_config); });  // UserError: unknown task
  const auto& spec = envs[0]->spec();
  if (spec.action_dim != mc.action_dim)
    throw UserError("eval: task '" + c.task + "' has " + std::to_string(spec.action_dim) +
                    "-dimensional actions, the model's action_dim is " + std::to_string(mc.action_dim));

  const Goals goals = c.goal_source == "expert" ? ExpertGoals(c, env_config, team) : DemoGoals(c, mc);

  // the trainer evaluates mid-run: give the model back in the mode it came in
  struct RestoreMode {
    models::PolicyImpl& m;
    bool training;
    ~RestoreMode() { m.train(training); }
  } restore{*model, model->is_training()};
  deploy::ControllerOptions po;
  po.num_envs = E;
  po.mode = c.mode;
  po.target_return = c.target_return;  // each episode's is set after its Reset
  po.return_scale = c.return_scale;
  po.reward_type = c.reward_type;
  po.return_discount = c.return_discount;
  auto params = model->parameters();
  if (!params.empty()) po.device = params.front().device().str();  // stay where the model is
  deploy::Controller policy(model, po);
  const std::string video_camera = spec.cameras.empty() ? "corner" : spec.cameras.front();

  // an env slot runs one episode at a time; episodes go to slots in order
  struct Slot {
    int episode = -1;  // -1: idle
    envs::Observation obs;
    int run = 0;  // consecutive success steps
    EpisodeResult result;
    bool record = false;
    std::vector<envs::LabelledFrame> frames;
    std::vector<int> flags;
  };
  std::vector<Slot> slots(E);
  out.goal_fallbacks = goals.fallbacks;
  out.episodes.resize(mine.size());
  std::vector<int> position(c.episodes, -1);  // episode -> its row of out.episodes
  for (size_t k = 0; k < mine.size(); ++k) position[mine[k]] = static_cast<int>(k);
  size_t next = 0;
  auto is_video = [&](int ep) {
    return std::find(c.video_episodes.begin(), c.video_episodes.end(), ep) != c.video_episodes.end();
  };
  auto grab = [&](Slot& s) {  // a video frame of the slot's current state
    auto& env = *envs[&s - slots.data()];
    s.frames.push_back({env.Render(video_camera, c.video_size, c.video_size), "", envs::LabelColor::kPlain});
  };
  // starts episode `ep` on slot `i` (env reset on the worker; the policy reset after)
  auto start = [&](int i, int ep) {
    Slot& s = slots[i];
    s = Slot();
    s.episode = ep;
    s.result.episode = ep;
    s.result.seed = c.seed + ep;
    s.result.target_return = EpisodeTargetReturn(c, s.result.seed);
    s.record = is_video(ep);
    s.obs = envs[i]->Reset(s.result.seed);
    if (s.record) grab(s);
  };
  auto finish = [&](Slot& s) {
    if (s.record) {
      const auto color = s.result.success ? envs::LabelColor::kSuccess : envs::LabelColor::kFailure;
      const std::string verdict = s.result.success ? "success" : "failure";
      for (size_t t = 0; t < s.frames.size(); ++t) {
        auto& f = s.frames[t];
        f.label = c.task + " ep " + std::to_string(s.episode) + "  t=" + std::to_string(t) + "  " + verdict +
                  (t > 0 && s.flags[t - 1] ? " *" : "");
        f.color = color;
      }
      s.result.video = VideoName(c, s.episode, s.result.success);
      envs::WriteLabelledVideo(s.result.video, s.frames);
      s.frames.clear();
    }
    out.episodes[position[s.episode]] = s.result;
    s.episode = -1;
  };

  const auto t0 = std::chrono::steady_clock::now();
  {
    std::vector<int> first;
    for (int i = 0; i < E; ++i) first.push_back(mine[next++]);
    ForOwned(team, all_slots, [&](int i) { start(i, first[i]); });
    for (int i = 0; i < E; ++i) {
      policy.Reset(i, goals.obs[first[i] % goals.obs.size()]);
      policy.SetTargetReturn(i, slots[i].result.target_return);
    }
  }
  for (;;) {
    std::vector<int> active;
    std::vector<const envs::Observation*> obs;
    for (int i = 0; i < E; ++i)
      if (slots[i].episode >= 0) {
        active.push_back(i);
        obs.push_back(&slots[i].obs);
      }
    if (active.empty()) break;
    const auto actions = policy.ActBatch(active, obs);  // one model call for every running env
    std::vector<int> done(E, 0), index_of(E, -1);
    std::vector<double> reward(E, 0);
    std::vector<int> success(E, 0);
    for (size_t k = 0; k < active.size(); ++k) index_of[active[k]] = static_cast<int>(k);
    ForOwned(team, active, [&](int i) {
      Slot& s = slots[i];
      envs::StepResult r = envs[i]->Step(actions[index_of[i]]);
      reward[i] = r.reward;
      success[i] = r.success;
      ++s.result.length;
      s.run = r.success ? s.run + 1 : 0;
      if (r.success && s.result.first_success < 0) s.result.first_success = s.result.length;
      if (s.run >= c.success_hold) s.result.success = true;
      if (s.record) {
        grab(s);
        s.flags.push_back(r.success);
      }
      s.obs = std::move(r.obs);
      done[i] = s.result.success || r.terminated || r.truncated;
      if (done[i]) finish(s);  // writes its video here, on the owning thread
    });
    for (int i : active)
      if (!done[i]) policy.AddReward(i, reward[i], success[i]);  // the return-to-go of the next step
    // refill finished slots in episode order
    std::vector<int> refill, episode_of(E, -1);
    for (int i : active)
      if (done[i] && next < mine.size()) {
        refill.push_back(i);
        episode_of[i] = mine[next++];
      }
    if (refill.empty()) continue;
    ForOwned(team, refill, [&](int i) { start(i, episode_of[i]); });
    for (int i : refill) {
      policy.Reset(i, goals.obs[episode_of[i] % goals.obs.size()]);
      policy.SetTargetReturn(i, slots[i].result.target_return);
    }
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Tally(&out);
  return out;
}

}  // namespace

EvalResult Evaluate(const std::shared_ptr<models::PolicyImpl>& model, const EvalConfig& c) {
  c.Validate("eval");
  std::vector<int> all(c.episodes);
  for (int i = 0; i < c.episodes; ++i) all[i] = i;
  return RunEpisodes(model, c, all);
}

EvalResult Evaluate(const std::shared_ptr<models::PolicyImpl>& model, const EvalConfig& c, distributed::Group* group) {
  if (!group || group->size() == 1) return Evaluate(model, c);
  c.Validate("eval");
  const int rank = group->rank(), n = group->size();
  std::vector<int> mine;
  for (int i = rank; i < c.episodes; i += n) mine.push_back(i);
  const auto t0 = std::chrono::steady_clock::now();
  EvalResult part = RunEpisodes(model, c, mine);
  // every rank's rows into one table: [success, length, first_success, target_return] per
  // episode, then the goal fallbacks (each rank builds the same goals: rank 0's count)
  constexpr int F = 4;
  std::vector<double> t(c.episodes * F + 1, 0.0);
  for (const auto& e : part.episodes) {
    t[e.episode * F + 0] = e.success;
    t[e.episode * F + 1] = e.length;
    t[e.episode * F + 2] = e.first_success;
    t[e.episode * F + 3] = e.target_return;
  }
  if (rank == 0) t[c.episodes * F] = part.goal_fallbacks;
  t = group->SumValues(t);
  EvalResult out;
  out.task = c.task;
  out.goal_fallbacks = static_cast<int>(t[c.episodes * F]);
  for (int i = 0; i < c.episodes; ++i) {
    EpisodeResult e;
    e.episode = i;
    e.seed = c.seed + i;
    e.success = t[i * F + 0] > 0.5;
    e.length = static_cast<int>(t[i * F + 1]);
    e.first_success = static_cast<int>(t[i * F + 2]);
    e.target_return = t[i * F + 3];
    if (std::find(c.video_episodes.begin(), c.video_episodes.end(), i) != c.video_episodes.end())
      e.video = VideoName(c, i, e.success);  // written by the rank that ran it
    out.episodes.push_back(e);
  }
  Tally(&out);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

void WriteEpisodesCsv(const EvalResult& r, const std::string& path) {
  CsvWriter csv({"episode", "seed", "success", "length", "first_success", "video"});
  for (const auto& e : r.episodes) csv.Row({e.episode, e.seed, e.success, e.length, e.first_success, e.video});
  csv.Write(path);
}

}  // namespace plex::eval
