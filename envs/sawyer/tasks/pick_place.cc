// Tasks: bin-picking, hand-insert, box-close, pick-place, pick-place-wall, pick-out-of-hole,
// shelf-place.
#include <cmath>
#include <memory>

#include "envs/sawyer/tasks.h"

namespace plex::envs::sawyer {
namespace {

// pick-place: grasp a block and carry it to a goal point in the air.
class PickPlace : public Task {
 public:
  std::string WorldXml() const override {
    return R"(    <body name="pickplace_obj" pos="0 0.6 0.02">
      <freejoint name="pickplace_obj"/>
      <geom type="box" size="0.02 0.02 0.02" rgba="0.9 0.5 0.1 1" density="1000" friction="1.5 0.01 0.001" condim="4"/>
    </body>
)";
  }
  void Bind(Scene& s) override {
    joint_ = s.Joint("pickplace_obj");
    body_ = s.Body("pickplace_obj");
  }
  void Reset(Scene& s, Rng& rng) override {
    Vec3 obj, goal;
    do {
      obj = {rng.Uniform(-0.1, 0.1), rng.Uniform(0.6, 0.7), 0.02};
      goal = {rng.Uniform(-0.1, 0.1), rng.Uniform(0.8, 0.9), rng.Uniform(0.05, 0.3)};
    } while (DistXY(obj, goal) < 0.15);
    s.SetFreePose(joint_, obj);
    goal_ = goal;
    s.SetGoalMarker(goal_);
  }
  ObjectState Objects(const Scene& s) const override {
    ObjectState o;
    o.pos1 = s.BodyPos(body_);
    o.quat1 = s.BodyQuat(body_);
    return o;
  }
  Vec3 Goal(const Scene&) const override { return goal_; }
  bool Success(const Scene& s) const override { return Dist(s.BodyPos(body_), goal_) < 0.07; }

 private:
  int joint_ = -1, body_ = -1;
  Vec3 goal_{0, 0.85, 0.2};
};

std::vector<double> PickPlaceExpert(const StateView& o) {
  const double dxy = DistXY(o.hand, o.pos1);
  const double dz = o.hand[2] - o.pos1[2];
  const bool closed = o.opening < 0.65;
  const bool near = dxy < 0.02 && std::abs(dz) < 0.015;
  if (closed && near) return MoveTo(o.hand, o.goal, 10.0, 1.0);          // carry
  if (near) return MoveTo(o.hand, o.hand, 10.0, 1.0);                     // close the fingers
  if (dxy > 0.02) return MoveTo(o.hand, Add(o.pos1, {0, 0, 0.1}), 10.0, -1.0);  // above the object
  return MoveTo(o.hand, o.pos1, 10.0, -1.0);                                  // descend
}

}  // namespace

void AddPickPlaceTasks(std::vector<TaskEntry>* out) {
  out->push_back({"pick-place", "grasp a block and carry it to a goal point in the air",
                  [] { return std::unique_ptr<Task>(new PickPlace); },
                  [] { return std::unique_ptr<Expert>(new FunctionExpert(PickPlaceExpert)); }});
}

}  // namespace plex::envs::sawyer
