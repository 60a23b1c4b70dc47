// Reaching and pushing tasks: reach, reach-wall, push, push-wall, push-back, soccer, sweep,
// sweep-into.
#include <memory>

#include "envs/sawyer/tasks.h"

namespace plex::envs::sawyer {
namespace {

// reach: move the hand to a goal point in the air; a puck sits on the table as object 1.
class Reach : public Task {
 public:
  std::string WorldXml() const override {
    return R"(    <body name="puck" pos="0 0.6 0.02">
      <freejoint name="puck"/>
      <geom type="cylinder" size="0.02 0.02" rgba="0.2 0.4 0.8 1" density="500"/>
    </body>
)";
  }
  void Bind(Scene& s) override {
    puck_ = s.Joint("puck");
    puck_body_ = s.Body("puck");
  }
  void Reset(Scene& s, Rng& rng) override {
    // object and goal at least 0.15 m apart, as Meta-World rejects closer samples
    Vec3 obj, goal;
    do {
      obj = {rng.Uniform(-0.1, 0.1), rng.Uniform(0.6, 0.7), 0.02};
      goal = {rng.Uniform(-0.1, 0.1), rng.Uniform(0.8, 0.9), rng.Uniform(0.05, 0.3)};
    } while (DistXY(obj, goal) < 0.15);
    s.SetFreePose(puck_, obj);
    goal_ = goal;
    s.SetGoalMarker(goal_);
  }
  ObjectState Objects(const Scene& s) const override {
    ObjectState o;
    o.pos1 = s.BodyPos(puck_body_);
    o.quat1 = s.BodyQuat(puck_body_);
    return o;
  }
  Vec3 Goal(const Scene&) const override { return goal_; }
  bool Success(const Scene& s) const override { return Dist(s.Hand(), goal_) < 0.05; }

 private:
  int puck_ = -1, puck_body_ = -1;
  Vec3 goal_{0, 0.85, 0.2};
};

std::vector<double> ReachExpert(const StateView& o) { return MoveTo(o.hand, o.goal, 5.0, 0.0); }

}  // namespace

void AddPushTasks(std::vector<TaskEntry>* out) {
  out->push_back({"reach", "move the hand to a goal point above the table",
                  [] { return std::unique_ptr<Task>(new Reach); },
                  [] { return std::unique_ptr<Expert>(new FunctionExpert(ReachExpert)); }});
}

}  // namespace plex::envs::sawyer
