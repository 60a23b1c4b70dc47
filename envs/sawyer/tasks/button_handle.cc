// Tasks: button-press, button-press-topdown, button-press-topdown-wall, button-press-wall, handle-press,
// handle-press-side, handle-pull, handle-pull-side, lever-pull, faucet-open, faucet-close, dial-turn.
//
// Three small parametrised designs cover the family:
//  - Button: a spring-loaded plunger (slide joint) in a housing, pressed along +y or -z, with an
//    optional wall between the robot and the button.
//  - Lever: an arm on a horizontal hinge with a spherical knob at its tip; pressed down from
//    above (handle-press*) or grasped and swung along its arc (handle-pull*, lever-pull).
//  - Rotary: a part turning about a vertical axis (faucet handle, dial) pushed tangentially at
//    a feature on its rim.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "envs/sawyer/tasks.h"

namespace plex::envs::sawyer {
namespace {

Vec3 Sample(Rng& rng, const Vec3& low, const Vec3& high) {
  return {rng.Uniform(low[0], high[0]), rng.Uniform(low[1], high[1]), rng.Uniform(low[2], high[2])};
}

constexpr double kGripClose = 1.0, kGripOpen = -1.0;

// `target` raised by up to `max_rise` as the hand's horizontal error `xy_err` grows: the hand
// comes down as it lines up instead of at a threshold, so action noise does not send it back up.
Vec3 Hover(const Vec3& target, double xy_err, double max_rise) {
  return {target[0], target[1], target[2] + std::clamp(3 * (xy_err - 0.008), 0.0, max_rise)};
}

// ---------------------------------------------------------------------------------------------
// Buttons. The button body's origin is the centre of the cap's outer face (object 1); it moves
// by `kButtonTravel` along the press direction, held out by a preloaded spring.

constexpr double kButtonTravel = 0.045;
constexpr double kButtonSuccess = 0.02;  // pressed to within this of the fully-pressed position

struct ButtonSpec {
  bool topdown;    // pressed along -z from above (else along +y, away from the robot)
  bool wall;       // a wall between the robot and the button
  Vec3 low, high;  // housing position box
};

// Where things are in the housing's frame. Front: housing face at y = 0, the cap 0.06 in front
// of it at height 0.11, a wall 0.065 in front of the cap, taller than the hand at pressing
// height. Top: housing top at z = 0.1, the cap 0.05 above it, a 0.2 high wall in front.
struct ButtonGeom {
  const char* box;   // the housing box's pos and size attributes
  Vec3 cap;          // the cap's rest position
  Vec3 press;        // unit press direction
  const char* stem;  // the plunger's fromto in the button's frame
  double wall_y, wall_top;
};
constexpr ButtonGeom kFrontButton{
    R"(pos="0 0.05 0.09" size="0.07 0.05 0.09")", {0, -0.06, 0.11}, {0, 1, 0}, "0 0 0 0 0.06 0", -0.125, 0.17};
constexpr ButtonGeom kTopButton{
    R"(pos="0 0 0.05" size="0.06 0.06 0.05")", {0, 0, 0.15}, {0, 0, -1}, "0 0 0 0 0 -0.05", -0.11, 0.2};
const ButtonGeom& GeomOf(const ButtonSpec& spec) { return spec.topdown ? kTopButton : kFrontButton; }

class Button : public Task {
 public:
  explicit Button(const ButtonSpec& spec) : spec_(spec), g_(GeomOf(spec)) {}

  std::string WorldXml() const override {
    const std::string wall =
        spec_.wall
            ? Fmt(R"(      <geom name="button_wall" type="box" pos="0 %.3f %.3f" size="0.12 0.01 %.3f" rgba="0.85 0.85 0.8 1"/>)"
                  "\n",
                  g_.wall_y, g_.wall_top / 2, g_.wall_top / 2)
            : "";
    return Fmt(R"(    <body name="button_housing" pos="0 0.85 0">
      <geom name="button_box" type="box" %s rgba="0.25 0.3 0.5 1"/>
%s      <body name="button" pos="%.3f %.3f %.3f">
        <joint name="button_slide" type="slide" axis="%g %g %g" range="0 %.3f" stiffness="100" springref="-0.02" damping="2"/>
        <geom name="button_cap" type="cylinder" fromto="%s" size="0.022" rgba="0.85 0.12 0.12 1"/>
      </body>
    </body>
)",
               g_.box, wall.c_str(), g_.cap[0], g_.cap[1], g_.cap[2], g_.press[0], g_.press[1], g_.press[2],
               kButtonTravel, g_.stem);
  }
  // the housing is welded to the world, so MuJoCo's parent-child filter does not apply
  std::string ExtraXml() const override {
    return "  <contact><exclude body1=\"button_housing\" body2=\"button\"/></contact>\n";
  }
  void Bind(Scene& s) override {
    housing_ = s.Body("button_housing");
    button_ = s.Body("button");
    slide_ = s.Joint("button_slide");
  }
  void Reset(Scene& s, Rng& rng) override {
    const Vec3 p = Sample(rng, spec_.low, spec_.high);
    s.SetBodyPos(housing_, p);
    s.SetQpos(slide_, 0);
    goal_ = Add(Add(p, g_.cap), Scale(g_.press, kButtonTravel));
    s.SetGoalMarker(goal_);
  }
  ObjectState Objects(const Scene& s) const override { return BodyObjects(s, button_); }
  Vec3 Goal(const Scene&) const override { return goal_; }
  bool Success(const Scene& s) const override { return s.Qpos(slide_) > kButtonTravel - kButtonSuccess; }

 private:
  ButtonSpec spec_;
  const ButtonGeom& g_;
  int housing_ = -1, button_ = -1, slide_ = -1;
  Vec3 goal_{0, 0, 0};
};

// Presses with the closed fingertips: the pads' front face (front buttons) or their bottom
// (top buttons). With a wall it first climbs over the wall, then drops in behind it.
class ButtonExpert : public Expert {
 public:
  explicit ButtonExpert(const ButtonSpec& spec) : spec_(spec) {}
  std::vector<double> Act(const Observation& obs) override {
    const StateView o(obs.state);
    return spec_.topdown ? Top(o) : Front(o);
  }

 private:
  std::vector<double> Front(const StateView& o) const {
    const Vec3& h = o.hand;
    const Vec3& b = o.pos1;
    const double press_z = b[2] - 0.015;  // pads' centre at the cap's centre, palm above the cap
    const Vec3 stand{b[0], b[1] - 0.03, press_z};
    if (spec_.wall && h[1] < b[1] - 0.04) {
      // in front of (or above) the wall: climb first, then cross at the clearance height
      const double clear = kFrontButton.wall_top + 0.05;
      if (h[2] < clear - 0.02) return MoveTo(h, {b[0], h[1], clear}, 10, kGripClose);
      return MoveTo(h, {b[0], stand[1], clear}, 10, kGripClose);
    }
    if (std::abs(h[0] - b[0]) > 0.015 || std::abs(h[2] - press_z) > 0.015)
      return MoveTo(h, {b[0], spec_.wall ? stand[1] : b[1] - 0.04, press_z}, 10, kGripClose);
    // pads' front face (0.012 ahead of the tcp) pushed 0.01 past the fully-pressed cap
    return MoveTo(h, {b[0], o.goal[1] - 0.012 + 0.01, press_z}, 10, kGripClose);
  }
  std::vector<double> Top(const StateView& o) const {
    const Vec3& h = o.hand;
    const Vec3& b = o.pos1;
    if (spec_.wall && h[1] < b[1] - 0.06) {
      const double clear = kTopButton.wall_top + 0.05;
      if (h[2] < clear - 0.03) return MoveTo(h, {b[0], h[1], clear}, 10, kGripClose);
      return MoveTo(h, {b[0], b[1], clear}, 10, kGripClose);
    }
    // the pads' bottom still presses the cap with the fingertips up to ~0.02 off its axis
    const double err = DistXY(h, b);
    if (err > 0.02) return MoveTo(h, Hover({b[0], b[1], b[2] + 0.015}, err, 0.04), 25, kGripClose);
    // pads' bottom (0.005 below the tcp) pushed 0.01 past the fully-pressed cap
    return MoveTo(h, {b[0], b[1], o.goal[2] + 0.005 - 0.01}, 10, kGripClose);
  }
  ButtonSpec spec_;
};

constexpr ButtonSpec kButtonPress{false, false, {-0.1, 0.85, 0}, {0.1, 0.9, 0}};
constexpr ButtonSpec kButtonPressWall{false, true, {-0.1, 0.85, 0}, {0.1, 0.9, 0}};
constexpr ButtonSpec kButtonTopdown{true, false, {-0.1, 0.8, 0}, {0.1, 0.9, 0}};
constexpr ButtonSpec kButtonTopdownWall{true, true, {-0.1, 0.8, 0}, {0.1, 0.9, 0}};

// ---------------------------------------------------------------------------------------------
// Levers: a housing with a hinge at its face, an arm and a spherical knob (object 1) at the arm's
// tip. Front levers point at the robot (-y) and swing about x; side levers point along +x and
// swing about y, with the knob on a short stub toward the robot so the fingers, which close
// along x, can straddle it without touching the arm. Positive angles raise the knob. The knob
// sits on its own free hinge so a grasped knob need not turn in the fingers as the arm swings.

constexpr double kKnobRadius = 0.018;
constexpr double kGraspDrop = 0.015;  // tcp this far below the knob centre when grasping
// The fingers' point contact on the ball is too soft by default: the pads sink in and the grasp
// creeps. The ball's contact parameters win (priority) and are stiffer.
constexpr char kKnobContact[] =
    R"(priority="1" condim="4" friction="2 0.01 0.001" solref="0.005 1" solimp="0.99 0.999 0.001")";

struct LeverSpec {
  bool side;             // points along +x and swings about y (else points at the robot)
  bool grasp;            // swing it with a grasp (else press it down from above)
  double pivot_z;        // hinge height above the table
  double length;         // pivot to knob along the arm
  double lo, hi;         // joint range (rad)
  double start, target;  // angles at reset and at the goal (rad)
  double success_dist;   // knob within this of its goal position, or
  double success_angle;  // (when > 0) angle within this of the target
  Vec3 low, high;        // housing position box
  const char* arm_rgba;
  const char* knob_rgba;
};

class Lever : public Task {
 public:
  explicit Lever(const LeverSpec& spec) : spec_(spec) {}

  std::string WorldXml() const override {
    const LeverSpec& p = spec_;
    const double box_h = (p.pivot_z + 0.03) / 2;
    const Vec3 k = KnobOffset(p);
    const char* axis = p.side ? "0 -1 0" : "-1 0 0";
    // MuJoCo's friction loss is soft and lets a raised arm creep down under gravity, so a
    // raised rest pose is held against its upper limit by a preloaded spring
    const std::string spring = p.start >= p.hi ? Fmt(R"( stiffness="0.3" springref="%.4f")", p.hi + 0.3) : "";
    const Vec3 tip = p.side ? Vec3{p.length, 0, 0} : k;
    const std::string stub =
        p.side
            ? Fmt(R"(        <geom name="lever_stub" type="capsule" fromto="%.3f 0 0 %.3f %.3f 0" size="0.01" density="300" rgba="%s"/>)"
                  "\n",
                  tip[0], k[0], k[1], p.arm_rgba)
            : "";
    return Fmt(R"(    <body name="lever_housing" pos="0 0.8 0">
      <geom name="lever_box" type="box" pos="%.3f %.3f %.3f" size="0.04 0.04 %.3f" rgba="0.3 0.45 0.35 1"/>
      <body name="lever" pos="0 0 %.3f">
        <joint name="lever_hinge" axis="%s" range="%.4f %.4f" damping="0.3" frictionloss="0.1"%s/>
        <geom name="lever_arm" type="capsule" fromto="0 0 0 %.3f %.3f 0" size="0.01" density="300" rgba="%s"/>
%s        <body name="lever_knob" pos="%.3f %.3f %.3f">
          <joint name="lever_knob_spin" axis="%s" damping="0.001"/>
          <geom name="lever_ball" type="sphere" size="%.3f" density="300" rgba="%s" %s/>
        </body>
      </body>
    </body>
)",
               p.side ? -0.04 : 0.0, p.side ? 0.0 : 0.04, box_h, box_h, p.pivot_z, axis, p.lo, p.hi, spring.c_str(),
               tip[0], tip[1], p.arm_rgba, stub.c_str(), k[0], k[1], k[2], axis, kKnobRadius, p.knob_rgba,
               kKnobContact);
  }
  std::string ExtraXml() const override {
    return "  <contact><exclude body1=\"lever_housing\" body2=\"lever\"/></contact>\n";
  }
  void Bind(Scene& s) override {
    housing_ = s.Body("lever_housing");
    lever_ = s.Body("lever");
    knob_ = s.Body("lever_knob");
    hinge_ = s.Joint("lever_hinge");
    spin_ = s.Joint("lever_knob_spin");
  }
  void Reset(Scene& s, Rng& rng) override {
    const Vec3 p = Sample(rng, spec_.low, spec_.high);
    s.SetBodyPos(housing_, p);
    s.SetQpos(hinge_, spec_.start);
    s.SetQpos(spin_, 0);
    goal_ = KnobAt(spec_, Add(p, {0, 0, spec_.pivot_z}), spec_.target);
    s.SetGoalMarker(goal_);
  }
  ObjectState Objects(const Scene& s) const override {
    ObjectState o;
    o.pos1 = s.BodyPos(knob_);
    o.quat1 = s.BodyQuat(lever_);
    return o;
  }
  Vec3 Goal(const Scene&) const override { return goal_; }
  bool Success(const Scene& s) const override {
    if (spec_.success_angle > 0) return std::abs(s.Qpos(hinge_) - spec_.target) < spec_.success_angle;
    return Dist(s.BodyPos(knob_), goal_) < spec_.success_dist;
  }

  // geometry shared with the expert
  static Vec3 Axis(const LeverSpec& p) { return p.side ? Vec3{0, -1, 0} : Vec3{-1, 0, 0}; }
  static Vec3 KnobOffset(const LeverSpec& p) { return p.side ? Vec3{p.length, -0.04, 0} : Vec3{0, -p.length, 0}; }
  static Vec3 KnobAt(const LeverSpec& p, const Vec3& pivot, double angle) {
    return Add(pivot, RotateAbout(KnobOffset(p), Axis(p), angle));
  }

 private:
  LeverSpec spec_;
  int housing_ = -1, lever_ = -1, knob_ = -1, hinge_ = -1, spin_ = -1;
  Vec3 goal_{0, 0, 0};
};

// Press: closed fingertips onto the knob's top, then down past the goal. Grasp: straddle the
// knob with open fingers, close, then chase a point a little further along the knob's arc.
class LeverExpert : public Expert {
 public:
  explicit LeverExpert(const LeverSpec& spec) : spec_(spec) {}
  std::vector<double> Act(const Observation& obs) override {
    const StateView o(obs.state);
    const Vec3& h = o.hand;
    const Vec3& k = o.pos1;
    if (!spec_.grasp) {
      const double err = DistXY(h, k);
      // the pads' bottom is 0.005 below the tcp
      if (err > 0.012) return MoveTo(h, Hover({k[0], k[1], k[2] + kKnobRadius + 0.01}, err, 0.04), 25, kGripClose);
      return MoveTo(h, {k[0], k[1], o.goal[2] + kKnobRadius + 0.005 - 0.02}, 10, kGripClose);
    }
    const Vec3 grasp{k[0], k[1], k[2] - kGraspDrop};
    if (o.opening < 0.7 && Dist(h, grasp) < 0.03) {
      // step along the arc's tangent from where the grasp should be: commanding chords instead
      // would wind the mocap target up toward the pivot until the grasp slips
      const Vec3 axis = Lever::Axis(spec_);
      const double angle = AngleAbout(o.quat1, axis);
      const Vec3 radial = RotateAbout(Lever::KnobOffset(spec_), axis, angle);
      const double dir = spec_.target > angle ? 1.0 : -1.0;
      const Vec3 tangent = Scale(Cross(axis, radial), dir / std::sqrt(Dot(radial, radial)));
      const double step = std::min(0.03, std::abs(spec_.target - angle) * spec_.length);
      return MoveTo(h, Add(grasp, Scale(tangent, step)), 25, kGripClose);
    }
    const double err = DistXY(h, grasp);
    if (err > 0.02 || h[2] > grasp[2] + 0.01) return MoveTo(h, Hover(grasp, err, 0.07), 25, kGripOpen);
    return MoveTo(h, grasp, 25, kGripClose);
  }

 private:
  LeverSpec spec_;
};

// Handles: a 0.14 m arm pivoting 0.11 above the table, +-0.45 rad (knob travel ~0.12 m).
// lever-pull: a 0.16 m lever, horizontal toward the robot at reset, raised 90 deg to its limit.
constexpr char kHandleArm[] = "0.15 0.15 0.15 1", kHandleKnob[] = "0.95 0.5 0.1 1";
// clang-format off
//                                   side   grasp  pivot len   lo     hi               start target   dist  angle
constexpr LeverSpec kHandlePress    {false, false, 0.11, 0.14, -0.45, 0.45,            0.45, -0.45,   0.04, 0,
                                     {-0.1, 0.8, 0}, {0.1, 0.9, 0}, kHandleArm, kHandleKnob};
constexpr LeverSpec kHandlePressSide{true,  false, 0.11, 0.14, -0.45, 0.45,            0.45, -0.45,   0.04, 0,
                                     {-0.35, 0.6, 0}, {-0.25, 0.75, 0}, kHandleArm, kHandleKnob};
constexpr LeverSpec kHandlePull     {false, true,  0.11, 0.14, -0.45, 0.45,           -0.45,  0.45,   0.04, 0,
                                     {-0.1, 0.8, 0}, {0.1, 0.9, 0}, kHandleArm, kHandleKnob};
constexpr LeverSpec kHandlePullSide {true,  true,  0.11, 0.14, -0.45, 0.45,           -0.45,  0.45,   0.04, 0,
                                     {-0.35, 0.6, 0}, {-0.25, 0.75, 0}, kHandleArm, kHandleKnob};
constexpr LeverSpec kLeverPull      {false, true,  0.12, 0.16,  0,    kPi / 2 + 0.05,  0,     kPi / 2, 0,    7.5 * kPi / 180,
                                     {-0.1, 0.75, 0}, {0.1, 0.85, 0}, "0.75 0.75 0.8 1", "0.15 0.35 0.9 1"};
// clang-format on

// ---------------------------------------------------------------------------------------------
// Rotaries: a part on a vertical hinge whose rim feature (object 1: the faucet handle's end, the
// dial's peg) points at the robot (-y) at reset and is pushed round by 90 deg.

struct RotarySpec {
  bool dial;            // a dial with a peg (else a faucet with a handle)
  double sign;          // +1 counter-clockwise seen from above (the feature moves toward +x)
  double success_dist;  // feature within this of its goal position
  Vec3 low, high;       // base position box
};

// faucet: handle height, axis-to-knob length, knob radius; dial: peg centre height, axis-to-peg
// distance, peg radius
constexpr double kFaucetZ = 0.12, kFaucetLen = 0.15, kFaucetKnob = 0.016;
constexpr double kDialZ = 0.055, kDialPegR = 0.055, kDialPeg = 0.011;

class Rotary : public Task {
 public:
  explicit Rotary(const RotarySpec& spec) : spec_(spec) {}

  std::string WorldXml() const override {
    if (spec_.dial)
      return Fmt(R"(    <body name="dial_base" pos="0 0.75 0">
      <geom name="dial_plate" type="cylinder" pos="0 0 0.0025" size="0.08 0.0025" rgba="0.3 0.3 0.33 1"/>
      <body name="dial">
        <joint name="dial_hinge" axis="0 0 1" damping="0.05" frictionloss="0.01"/>
        <geom name="dial_disc" type="cylinder" pos="0 0 0.02" size="0.068 0.015" rgba="0.15 0.3 0.75 1"/>
        <geom name="dial_peg" type="cylinder" pos="0 %.3f %.3f" size="%.3f 0.02" rgba="0.95 0.8 0.1 1"/>
        <site name="dial_feature" pos="0 %.3f %.3f" size="0.002" rgba="0 0 0 0"/>
      </body>
    </body>
)",
                 -kDialPegR, kDialZ, kDialPeg, -kDialPegR, kDialZ);
    return Fmt(R"(    <body name="faucet_base" pos="0 0.82 0">
      <geom name="faucet_plate" type="cylinder" pos="0 0 0.005" size="0.05 0.005" rgba="0.7 0.7 0.75 1"/>
      <geom name="faucet_post" type="cylinder" pos="0 0 %.3f" size="0.02 %.3f" rgba="0.7 0.7 0.75 1"/>
      <body name="faucet" pos="0 0 %.3f">
        <joint name="faucet_hinge" axis="0 0 1" range="-1.9 1.9" damping="0.3" frictionloss="0.02"/>
        <geom name="faucet_hub" type="cylinder" size="0.028 0.015" rgba="0.6 0.1 0.1 1"/>
        <geom name="faucet_arm" type="capsule" fromto="0 0 0 0 %.3f 0" size="0.01" rgba="0.6 0.1 0.1 1"/>
        <geom name="faucet_knob" type="sphere" pos="0 %.3f 0" size="%.3f" rgba="0.95 0.55 0.1 1"/>
        <site name="faucet_feature" pos="0 %.3f 0" size="0.002" rgba="0 0 0 0"/>
      </body>
    </body>
)",
               (kFaucetZ - 0.015) / 2, (kFaucetZ - 0.015) / 2, kFaucetZ, -kFaucetLen, -kFaucetLen, kFaucetKnob,
               -kFaucetLen);
  }
  std::string ExtraXml() const override {
    const char* n = spec_.dial ? "dial" : "faucet";
    return Fmt("  <contact><exclude body1=\"%s_base\" body2=\"%s\"/></contact>\n", n, n);
  }
  void Bind(Scene& s) override {
    const std::string n = spec_.dial ? "dial" : "faucet";
    base_ = s.Body(n + "_base");
    body_ = s.Body(n);
    hinge_ = s.Joint(n + "_hinge");
    feature_ = s.Site(n + "_feature");
  }
  void Reset(Scene& s, Rng& rng) override {
    const Vec3 p = Sample(rng, spec_.low, spec_.high);
    s.SetBodyPos(base_, p);
    s.SetQpos(hinge_, 0);
    const double r = Radius(spec_);
    goal_ = Add(p, Add(RotateAbout({0, -r, 0}, {0, 0, 1}, spec_.sign * kPi / 2), {0, 0, Height(spec_)}));
    s.SetGoalMarker(goal_);
  }
  ObjectState Objects(const Scene& s) const override {
    ObjectState o;
    o.pos1 = s.SitePos(feature_);
    o.quat1 = s.BodyQuat(body_);
    return o;
  }
  Vec3 Goal(const Scene&) const override { return goal_; }
  bool Success(const Scene& s) const override { return Dist(s.SitePos(feature_), goal_) < spec_.success_dist; }

  static double Radius(const RotarySpec& p) { return p.dial ? kDialPegR : kFaucetLen; }
  static double Height(const RotarySpec& p) { return p.dial ? kDialZ : kFaucetZ; }

 private:
  RotarySpec spec_;
  int base_ = -1, body_ = -1, hinge_ = -1, feature_ = -1;
  Vec3 goal_{0, 0, 0};
};

// Closed fingertips come down just behind the feature (relative to the turning direction) and
// push it along its tangent until it is 90 deg round.
class RotaryExpert : public Expert {
 public:
  explicit RotaryExpert(const RotarySpec& spec) : spec_(spec) {}
  std::vector<double> Act(const Observation& obs) override {
    const StateView o(obs.state);
    const Vec3& h = o.hand;
    const double angle = AngleAbout(o.quat1, {0, 0, 1});
    const Vec3 out{std::sin(angle), -std::cos(angle), 0};  // axis -> feature
    const Vec3 tangent = Scale({std::cos(angle), std::sin(angle), 0}, spec_.sign);
    const Vec3 pivot = Sub(o.pos1, Scale(out, Rotary::Radius(spec_)));
    // the pads' side face (0.016 from the tcp) against the feature, a little inboard of its centre
    const double push_r = spec_.dial ? kDialPegR : kFaucetLen - 0.005;
    const double gap = 0.016 + (spec_.dial ? kDialPeg : kFaucetKnob) + 0.004;
    const double push_z = spec_.dial ? 0.045 : kFaucetZ - 0.02;
    Vec3 c = Sub(Add(pivot, Scale(out, push_r)), Scale(tangent, gap));
    c[2] = push_z;
    if (DistXY(h, c) > 0.02) return MoveTo(h, {c[0], c[1], push_z + 0.06}, 10, kGripClose);
    if (h[2] > push_z + 0.015) return MoveTo(h, c, 10, kGripClose);
    if (kPi / 2 - spec_.sign * angle < 0.03) return MoveTo(h, h, 10, kGripClose);
    return MoveTo(h, Add(c, Scale(tangent, 0.06)), 10, kGripClose);
  }

 private:
  RotarySpec spec_;
};

constexpr RotarySpec kFaucetOpen{false, 1.0, 0.07, {-0.1, 0.8, 0}, {0.1, 0.85, 0}};
constexpr RotarySpec kFaucetClose{false, -1.0, 0.07, {-0.1, 0.8, 0}, {0.1, 0.85, 0}};
constexpr RotarySpec kDialTurn{true, 1.0, 0.03, {-0.1, 0.7, 0}, {0.1, 0.8, 0}};

// One task table line for a task class, its expert class and the spec both are built from.
template <typename T, typename E, const auto& kSpec>
TaskEntry Entry(const char* name, const char* description) {
  return {name, description, [] { return std::unique_ptr<Task>(new T(kSpec)); },
          [] { return std::unique_ptr<Expert>(new E(kSpec)); }};
}

}  // namespace

void AddButtonHandleTasks(std::vector<TaskEntry>* out) {
  out->push_back(
      Entry<Button, ButtonExpert, kButtonPress>("button-press", "press a button on the front of a box along +y"));
  out->push_back(Entry<Button, ButtonExpert, kButtonPressWall>(
      "button-press-wall", "press a button on the front of a box, reaching over a wall in front of it"));
  out->push_back(
      Entry<Button, ButtonExpert, kButtonTopdown>("button-press-topdown", "press a button on top of a box down"));
  out->push_back(Entry<Button, ButtonExpert, kButtonTopdownWall>(
      "button-press-topdown-wall", "press a button on top of a box down, coming over a tall wall in front of it"));
  out->push_back(
      Entry<Lever, LeverExpert, kHandlePress>("handle-press", "press a raised handle pointing at the robot down"));
  out->push_back(
      Entry<Lever, LeverExpert, kHandlePressSide>("handle-press-side", "press a raised handle pointing sideways down"));
  out->push_back(Entry<Lever, LeverExpert, kHandlePull>("handle-pull",
                                                        "grasp a lowered handle pointing at the robot and pull it up"));
  out->push_back(Entry<Lever, LeverExpert, kHandlePullSide>("handle-pull-side",
                                                            "grasp a lowered handle pointing sideways and pull it up"));
  out->push_back(Entry<Lever, LeverExpert, kLeverPull>(
      "lever-pull", "grasp a horizontal lever's knob and swing the lever up 90 degrees"));
  out->push_back(Entry<Rotary, RotaryExpert, kFaucetOpen>(
      "faucet-open", "turn a faucet handle 90 degrees counter-clockwise by pushing its end"));
  out->push_back(Entry<Rotary, RotaryExpert, kFaucetClose>(
      "faucet-close", "turn a faucet handle 90 degrees clockwise by pushing its end"));
  out->push_back(
      Entry<Rotary, RotaryExpert, kDialTurn>("dial-turn", "turn a dial 90 degrees by pushing the peg on its rim"));
}

}  // namespace plex::envs::sawyer
