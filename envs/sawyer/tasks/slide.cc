// Sliding tasks: plate-slide, plate-slide-side, plate-slide-back, plate-slide-back-side,
// coffee-push, coffee-pull, coffee-button.
//
// Plate tasks: a flat plate is slid on the table into (or out of) an open cabinet with
// see-through walls and roof. The plate is wider than the open fingers, so the expert presses
// down on it and drags it with the pads' friction (2 against the table's 1).
// Coffee tasks: a machine with an overhanging head (spout below, a spring-loaded button on its
// front face) and a mug narrow enough to grasp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "envs/sawyer/tasks.h"

namespace plex::envs::sawyer {
namespace {

// unit vector from a to b in the table plane (zero if they coincide)
Vec3 DirXY(const Vec3& a, const Vec3& b) {
  const double d = DistXY(a, b);
  if (d < 1e-9) return {0, 0, 0};
  return {(b[0] - a[0]) / d, (b[1] - a[1]) / d, 0};
}

// a point in the table plane sampled uniformly from the box [lo, hi] (z is taken from lo)
Vec3 SampleXY(Rng& rng, const Vec3& lo, const Vec3& hi) {
  return {rng.Uniform(lo[0], hi[0]), rng.Uniform(lo[1], hi[1]), lo[2]};
}

// ---------------------------------------------------------------------------------------------
// Plate tasks

constexpr double kPlateHalf = 0.045;  // square, so it rests and slides on a multi-point contact
constexpr double kPlateHalfHeight = 0.01;
constexpr double kPlateSuccess = 0.07;

struct PlateLayout {
  Vec3 plate_lo, plate_hi;  // plate start box (xy)
  Vec3 goal_lo, goal_hi;    // goal box (xy)
  bool start_inside;        // the plate starts in the cabinet (the -back tasks)
  bool side;                // cabinet mouth faces +x; otherwise it faces the robot (-y)
};

// The cabinet is built with its mouth towards -y and yawed by 90 degrees for the side tasks:
// two side walls, a back wall and a roof, all translucent so the plate stays in view.
// The interior (0.18 wide, 0.14 deep, 0.15 high) fits the plate with the hand on top of it.
class PlateSlide : public Task {
 public:
  explicit PlateSlide(const PlateLayout& layout) : layout_(layout) {}

  TaskInfo Info() const override {
    TaskInfo info;
    // the pads (5 mm below the tcp) must get down to the plate top (z 0.02) and press on it
    info.hand_low[2] = 0.0;
    return info;
  }

  std::string WorldXml() const override {
    const char* quat = layout_.side ? "0.70711 0 0 0.70711" : "1 0 0 0";
    char buf[2048];
    std::snprintf(buf, sizeof(buf), R"(    <body name="plate_cabinet" pos="0 0.85 0" quat="%s">
      <geom type="box" pos="-0.1 0 0.075" size="0.01 0.08 0.075" rgba="0.3 0.6 0.3 0.5"/>
      <geom type="box" pos="0.1 0 0.075" size="0.01 0.08 0.075" rgba="0.3 0.6 0.3 0.5"/>
      <geom type="box" pos="0 0.08 0.075" size="0.11 0.01 0.075" rgba="0.3 0.6 0.3 0.5"/>
      <geom type="box" pos="0 0 0.16" size="0.11 0.09 0.01" rgba="0.3 0.6 0.3 0.3"/>
    </body>
    <body name="plate" pos="0 0.6 %.4f">
      <freejoint name="plate"/>
      <geom type="box" size="%.4f %.4f %.4f" density="500" rgba="0.15 0.35 0.85 1"/>
    </body>
)",
                  quat, kPlateHalfHeight, kPlateHalf, kPlateHalf, kPlateHalfHeight);
    return buf;
  }
  void Bind(Scene& s) override {
    plate_ = s.Joint("plate");
    plate_body_ = s.Body("plate");
    cabinet_ = s.Body("plate_cabinet");
  }
  void Reset(Scene& s, Rng& rng) override {
    Vec3 plate, goal;
    do {
      plate = SampleXY(rng, layout_.plate_lo, layout_.plate_hi);
      goal = SampleXY(rng, layout_.goal_lo, layout_.goal_hi);
    } while (DistXY(plate, goal) < 0.15);
    const Vec3& cabinet = layout_.start_inside ? plate : goal;
    s.SetBodyPos(cabinet_, {cabinet[0], cabinet[1], 0});
    s.SetFreePose(plate_, {plate[0], plate[1], kPlateHalfHeight});
    goal_ = {goal[0], goal[1], kPlateHalfHeight};
    s.SetGoalMarker(goal_);
  }
  ObjectState Objects(const Scene& s) const override { return BodyObjects(s, plate_body_); }
  Vec3 Goal(const Scene&) const override { return goal_; }
  bool Success(const Scene& s) const override { return Dist(s.BodyPos(plate_body_), goal_) < kPlateSuccess; }

 private:
  PlateLayout layout_;
  int plate_ = -1, plate_body_ = -1, cabinet_ = -1;
  Vec3 goal_{0, 0.85, kPlateHalfHeight};
};

// Press-and-drag. `approach` > 0 when the plate starts under the cabinet roof: the hand then
// comes in low from that far out on the goal side (the mouth) instead of from above.
std::vector<double> PlateExpert(const StateView& o, double approach) {
  constexpr double kP = 50.0;         // a high gain keeps the pads on the plate under action noise
  constexpr double kHover = 0.05;     // pads clear the plate top
  constexpr double kDragSpeed = 0.6;  // faster and the pads creep towards the plate's edge
  constexpr double kPadBelowTcp = 0.005;
  constexpr double kPressDepth = 0.003;
  const Vec3& plate = o.pos1;
  // the pads (5 mm below the tcp) touch the plate top
  const bool on_plate = o.hand[2] < plate[2] + kPlateHalfHeight + 0.008;
  const double dxy = DistXY(o.hand, plate);
  if (dxy > (on_plate ? 0.035 : 0.02)) {
    // get above the plate, through the mouth if it is covered; from below hover height go up
    // first, or the pads catch the plate's edge and flip it
    Vec3 target = plate;
    if (o.hand[2] > kHover + 0.015) target = Add(plate, Scale(DirXY(plate, o.goal), approach));
    if (o.hand[2] < kHover - 0.01 && dxy > 0.04) target = o.hand;
    target[2] = kHover;
    return MoveTo(o.hand, target, kP, 1.0);
  }
  // press down, then drag while pressing. The tcp aims 3 mm below where the pads touch the
  // plate top: the depth sets the pressing force (the expert integrates the mocap down until
  // the hand gets there), enough for the pads' friction to beat the table's
  const double press_z = plate[2] + kPlateHalfHeight + kPadBelowTcp - kPressDepth;
  if (!on_plate) return MoveTo(o.hand, {plate[0], plate[1], press_z}, kP, 1.0);
  std::vector<double> a = MoveTo(o.hand, {o.goal[0], o.goal[1], press_z}, kP, 1.0);
  for (int i = 0; i < 2; ++i) a[i] = std::clamp(a[i], -kDragSpeed, kDragSpeed);
  return a;
}

// plate box, goal box, plate starts inside, side cabinet
const PlateLayout kPlateSlideLayout{{-0.05, 0.58, 0}, {0.05, 0.62, 0}, {-0.1, 0.85, 0}, {0.1, 0.9, 0}, false, false};
const PlateLayout kPlateSlideSideLayout{{-0.05, 0.58, 0}, {0.05, 0.62, 0}, {-0.3, 0.54, 0},
                                        {-0.25, 0.66, 0}, false,           true};
const PlateLayout kPlateSlideBackLayout{
    {-0.05, 0.85, 0}, {0.05, 0.88, 0}, {-0.1, 0.58, 0}, {0.1, 0.65, 0}, true, false};
const PlateLayout kPlateSlideBackSideLayout{
    {-0.3, 0.55, 0}, {-0.25, 0.65, 0}, {-0.05, 0.55, 0}, {0.15, 0.65, 0}, true, true};

// ---------------------------------------------------------------------------------------------
// Coffee tasks

constexpr double kMugHalfHeight = 0.035;
constexpr double kMugSuccess = 0.07;
constexpr Vec3 kButtonRest{0.025, -0.08, 0.30};  // button centre in the machine frame
constexpr double kButtonTravel = 0.03;           // full press
constexpr double kButtonSuccess = 0.01;          // within 1 cm of full press: pressed >= 2 cm
constexpr double kPalmAboveTcp = 0.055;          // the palm centre above the tcp: it presses the button

// The machine, with its origin on the table under the spout: a pillar to the right (+x) and a
// head on top of it overhanging the spot, a spout below the head and a button (a slide joint
// pushed along +y) on the head's front face. Nothing stands behind the spot, so the mug stays
// in view of the corner camera, which looks from behind the table.
class CoffeeMachineTask : public Task {
 public:
  // The machine is welded to the world, so MuJoCo's parent-child filter does not keep the
  // button from colliding with the head it slides into: exclude that pair.
  std::string ExtraXml() const override {
    return R"(  <contact>
    <exclude body1="coffee_machine" body2="coffee_button"/>
  </contact>
)";
  }

 protected:
  static std::string MachineXml() {
    return R"(    <body name="coffee_machine" pos="0 0.75 0">
      <geom type="box" pos="0.1 0 0.17" size="0.05 0.08 0.17" rgba="0.2 0.2 0.24 1"/>
      <geom type="box" pos="0.025 0 0.30" size="0.075 0.06 0.04" rgba="0.75 0.75 0.78 1"/>
      <geom type="cylinder" pos="0 0 0.245" size="0.012 0.015" rgba="0.2 0.2 0.24 1" contype="0" conaffinity="0"/>
      <body name="coffee_button" pos="0.025 -0.08 0.30">
        <joint name="coffee_button" type="slide" axis="0 1 0" range="0 0.03" stiffness="40" springref="0" damping="1"/>
        <geom type="cylinder" zaxis="0 1 0" size="0.02 0.02" rgba="0.1 0.8 0.2 1"/>
      </body>
    </body>
)";
  }
};

struct MugLayout {
  Vec3 mug_lo, mug_hi;    // mug start box (xy)
  Vec3 goal_lo, goal_hi;  // goal box (xy)
  bool start_under;       // the mug starts under the spout (coffee-pull); else the goal is there
};

class CoffeeMug : public CoffeeMachineTask {
 public:
  explicit CoffeeMug(const MugLayout& layout) : layout_(layout) {}

  TaskInfo Info() const override {
    TaskInfo info;
    info.hand_low[2] = 0.02;  // the pads stay off the table, still low enough to grasp the mug's middle
    return info;
  }

  std::string WorldXml() const override {
    // 5 cm across (the open fingers span 7.4 cm); the handle faces the robot, between the
    // fingers when they close on the mug along x. The fingers are light (10 g), so they sink
    // deep into the default soft contact and let the mug roll in the grasp: the mug's contacts
    // use a stiffer solref (solmix makes its own win).
    return MachineXml() + R"(    <body name="coffee_mug" pos="0 0.6 0.035">
      <freejoint name="coffee_mug"/>
      <geom type="cylinder" size="0.025 0.035" density="800" solmix="100" solref="0.005 1" rgba="0.95 0.55 0.15 1"/>
      <geom type="box" pos="0 -0.032 0.003" size="0.006 0.01 0.02" density="800" rgba="0.95 0.55 0.15 1"/>
    </body>
)";
  }
  void Bind(Scene& s) override {
    mug_ = s.Joint("coffee_mug");
    mug_body_ = s.Body("coffee_mug");
    machine_ = s.Body("coffee_machine");
  }
  void Reset(Scene& s, Rng& rng) override {
    Vec3 mug, goal;
    do {
      mug = SampleXY(rng, layout_.mug_lo, layout_.mug_hi);
      goal = SampleXY(rng, layout_.goal_lo, layout_.goal_hi);
    } while (DistXY(mug, goal) < 0.15);
    const Vec3& spout = layout_.start_under ? mug : goal;
    s.SetBodyPos(machine_, {spout[0], spout[1], 0});
    s.SetFreePose(mug_, {mug[0], mug[1], kMugHalfHeight});
    goal_ = {goal[0], goal[1], kMugHalfHeight};
    s.SetGoalMarker(goal_);
  }
  ObjectState Objects(const Scene& s) const override { return BodyObjects(s, mug_body_); }
  Vec3 Goal(const Scene&) const override { return goal_; }
  bool Success(const Scene& s) const override { return Dist(s.BodyPos(mug_body_), goal_) < kMugSuccess; }

 private:
  MugLayout layout_;
  int mug_ = -1, mug_body_ = -1, machine_ = -1;
  Vec3 goal_{0, 0.75, kMugHalfHeight};
};

// Grasp and carry. The tcp goes 3 mm below the mug centre: the pads hold it around its middle
// and the palm still clears its top. `under_head`: the mug starts under the machine head, so
// the hand comes in low from the front.
std::vector<double> MugExpert(const StateView& o, bool under_head) {
  constexpr double kP = 50.0;          // a high gain keeps the grasp centred under action noise
  constexpr double kCarrySpeed = 0.5;  // faster and the mug slips in the grasp
  constexpr double kSlideSpeed = 0.3;  // sliding in faster overshoots the mug centre
  const Vec3 grasp = Add(o.pos1, {0, 0, -0.003});
  const Vec3 rel = Sub(o.hand, grasp);
  const double dxy = DistXY(o.hand, grasp);
  // The fingers stopped on the mug (fully closed reads 0, around the mug about 0.65): carry
  // it 2 cm above the table, one axis first so the fingers stay clear of the machine's pillar
  // (out from under the head first, in line with the spout first). The fingers are
  // force-driven, so a held mug can drift along x between them.
  const bool held = o.opening > 0.25 && o.opening < 0.72 && std::abs(rel[0]) < 0.04 && std::abs(rel[1]) < 0.02 &&
                    std::abs(rel[2]) < 0.025;
  if (held) {
    Vec3 carry = Add(o.goal, {0, 0, 0.02});
    if (under_head && std::abs(o.hand[1] - carry[1]) > 0.02) carry[0] = o.hand[0];
    if (!under_head && std::abs(o.hand[0] - carry[0]) > 0.02) carry[1] = o.hand[1];
    std::vector<double> a = MoveTo(o.hand, carry, kP, 1.0);
    for (int i = 0; i < 2; ++i) a[i] = std::clamp(a[i], -kCarrySpeed, kCarrySpeed);
    return a;
  }
  // close, centring gently: chasing a mug the fingers already touch would drag it along
  if (dxy < 0.02 && std::abs(rel[2]) < 0.012) {
    std::vector<double> a = MoveTo(o.hand, grasp, kP, 1.0);
    for (int i = 0; i < 2; ++i) a[i] *= 0.1;
    return a;
  }
  if (dxy < 0.02) return MoveTo(o.hand, grasp, kP, -1.0);                     // descend
  if (!under_head) return MoveTo(o.hand, Add(grasp, {0, 0, 0.1}), kP, -1.0);  // get above it
  // get low in front of it, then slide in with the fingers around it
  if (o.hand[2] > grasp[2] + 0.02) return MoveTo(o.hand, Add(grasp, {0, -0.12, 0}), kP, -1.0);
  std::vector<double> a = MoveTo(o.hand, grasp, kP, -1.0);
  if (dxy < 0.05) {
    for (int i = 0; i < 2; ++i) a[i] = std::clamp(a[i], -kSlideSpeed, kSlideSpeed);
  }
  return a;
}

const MugLayout kCoffeePushLayout{{-0.1, 0.55, 0}, {0.1, 0.65, 0}, {-0.05, 0.75, 0}, {0.05, 0.8, 0}, false};
const MugLayout kCoffeePullLayout{{-0.05, 0.72, 0}, {0.05, 0.77, 0}, {-0.1, 0.55, 0}, {0.1, 0.62, 0}, true};

// coffee-button: press the machine's button along +y. Object 1 is the button; the goal is the
// fully pressed button position.
class CoffeeButton : public CoffeeMachineTask {
 public:
  std::string WorldXml() const override { return MachineXml(); }
  void Bind(Scene& s) override {
    machine_ = s.Body("coffee_machine");
    button_ = s.Joint("coffee_button");
    button_body_ = s.Body("coffee_button");
  }
  void Reset(Scene& s, Rng& rng) override {
    const Vec3 machine = SampleXY(rng, {-0.1, 0.75, 0}, {0.1, 0.8, 0});
    s.SetBodyPos(machine_, machine);
    s.SetQpos(button_, 0);
    goal_ = Add(machine, Add(kButtonRest, {0, kButtonTravel, 0}));  // fully pressed
    s.SetGoalMarker(goal_);
  }
  ObjectState Objects(const Scene& s) const override { return BodyObjects(s, button_body_); }
  Vec3 Goal(const Scene&) const override { return goal_; }
  bool Success(const Scene& s) const override { return Dist(s.BodyPos(button_body_), goal_) < kButtonSuccess; }

 private:
  int machine_ = -1, button_ = -1, button_body_ = -1;
  Vec3 goal_{0, 0.7, kButtonRest[2]};
};

// Line the palm up with the button in front of it, then push through. The palm is much wider
// than the button, so x needs less care than z.
std::vector<double> CoffeeButtonExpert(const StateView& o) {
  const Vec3 aim = {o.pos1[0], o.pos1[1], o.pos1[2] - kPalmAboveTcp};
  const bool lined_up = std::abs(o.hand[0] - aim[0]) < 0.03 && std::abs(o.hand[2] - aim[2]) < 0.015;
  if (!lined_up) return MoveTo(o.hand, Add(aim, {0, -0.07, 0}), 25.0, -1.0);
  return MoveTo(o.hand, Add(aim, {0, 0.05, 0}), 25.0, -1.0);
}

template <class T, class Layout>
std::unique_ptr<Task> Make(const Layout& layout) {
  return std::unique_ptr<Task>(new T(layout));
}
std::unique_ptr<Expert> MakeExpert(FunctionExpert::Fn fn) { return std::unique_ptr<Expert>(new FunctionExpert(fn)); }

}  // namespace

void AddSlideTasks(std::vector<TaskEntry>* out) {
  out->push_back({"plate-slide", "slide a plate along the table into a cabinet behind it",
                  [] { return Make<PlateSlide>(kPlateSlideLayout); },
                  [] { return MakeExpert([](const StateView& o) { return PlateExpert(o, 0.0); }); }});
  out->push_back({"plate-slide-side", "slide a plate sideways into a cabinet to its left",
                  [] { return Make<PlateSlide>(kPlateSlideSideLayout); },
                  [] { return MakeExpert([](const StateView& o) { return PlateExpert(o, 0.0); }); }});
  out->push_back({"plate-slide-back", "pull a plate out of a cabinet towards the robot",
                  [] { return Make<PlateSlide>(kPlateSlideBackLayout); },
                  [] { return MakeExpert([](const StateView& o) { return PlateExpert(o, 0.15); }); }});
  out->push_back({"plate-slide-back-side", "pull a plate sideways out of a cabinet on the left",
                  [] { return Make<PlateSlide>(kPlateSlideBackSideLayout); },
                  [] { return MakeExpert([](const StateView& o) { return PlateExpert(o, 0.15); }); }});
  out->push_back({"coffee-push", "move a mug from the front of the table to under the coffee machine's spout",
                  [] { return Make<CoffeeMug>(kCoffeePushLayout); },
                  [] { return MakeExpert([](const StateView& o) { return MugExpert(o, false); }); }});
  out->push_back({"coffee-pull", "pull a mug out from under the coffee machine's spout to a goal in front",
                  [] { return Make<CoffeeMug>(kCoffeePullLayout); },
                  [] { return MakeExpert([](const StateView& o) { return MugExpert(o, true); }); }});
  out->push_back({"coffee-button", "press the button on the front of the coffee machine",
                  [] { return std::unique_ptr<Task>(new CoffeeButton); },
                  [] { return MakeExpert(CoffeeButtonExpert); }});
}

}  // namespace plex::envs::sawyer
