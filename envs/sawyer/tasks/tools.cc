// Tool-use tasks: basketball, assembly, disassemble, peg-insert-side, peg-unplug-side, hammer,
// stick-push, stick-pull. Every one starts with a grasp. Our fingers close along world x, so
// each grasped part (ball, nut handle, peg, hammer handle, stick) is 0.03-0.05 m wide in x and
// long parts lie along y; the "sideways" motions (insertion, hammering, pushing) run along y.
// Grasped parts get torsional friction 0.05 (condim 4 with the pads): with less they pivot round
// the pads' normal (world x) under their own weight.
#include <algorithm>
#include <cmath>
#include <memory>

#include "envs/sawyer/tasks.h"

namespace plex::envs::sawyer {
namespace {

constexpr double kP = 25.0;         // Meta-World's usual expert gain (10 or 25)
constexpr double kOpenGap = 0.074;  // between the pads, fully open

// A point fixed in an object (object frame `local`), in world coordinates.
Vec3 PointOn(const Vec3& pos, const Quat& quat, const Vec3& local) { return Add(pos, Rotate(quat, local)); }

// Meta-World's pick phases as one stateless step: above the point `part` to hold, descend, close.
// Returns true with `act` set while it is still getting hold, false once the part is held. "Held"
// (the fingers stopped on the part's `width` along x, near the grip point) is looser than "at" so
// that a held part lagging the hand a little is not let go; fingers closed on nothing read as not
// held.
bool Grasp(const StateView& o, const Vec3& part, double width, std::vector<double>* act) {
  // the tcp is at the pads' lower end: hold the part a little above it, so more of the pads
  // overlap the part and a slip does not lose it at once
  const Vec3 grip = Sub(part, {0, 0, 0.008});
  const double dxy = DistXY(o.hand, grip), dz = std::abs(o.hand[2] - grip[2]);
  const double touching = width / kOpenGap;  // the opening when the pads touch the part
  const bool on_part = o.opening < touching + 0.06 && o.opening > touching - 0.12;
  if (on_part && dxy < 0.03 && dz < 0.03) return false;
  // keep closing once started, so that a jostled hand does not let go again
  const bool closing = o.opening < 0.95 && o.opening > touching - 0.12 && dxy < 0.025 && dz < 0.025;
  if ((dxy < 0.015 && dz < 0.015) || closing)
    *act = MoveTo(o.hand, grip, kP, 1.0);
  else if (dxy > 0.02)
    *act = MoveTo(o.hand, {grip[0], grip[1], grip[2] + 0.1}, kP, -1.0);
  else
    *act = MoveTo(o.hand, grip, kP, -1.0);
  return true;
}

// Moves a held part's point `part` towards `target` (the hand moves by the same offset).
std::vector<double> Carry(const StateView& o, const Vec3& part, const Vec3& target, double p = kP) {
  return MoveTo(o.hand, Add(o.hand, Sub(target, part)), p, 1.0);
}

// Carry at about half the hand's full speed (the target is clipped to kReach ahead of the part):
// a thermos shoved at full speed rocks and slides on.
std::vector<double> CarrySlowly(const StateView& o, const Vec3& part, const Vec3& target) {
  constexpr double kReach = 0.024;  // x kP = 0.6 of the full step
  Vec3 d = Sub(target, part);
  const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  if (n > kReach) d = Scale(d, kReach / n);
  return Carry(o, part, Add(part, d));
}

// The shared part of every task here: a fixed goal point sampled at reset.
class ToolTask : public Task {
 public:
  Vec3 Goal(const Scene&) const override { return goal_; }

 protected:
  void PlaceGoal(Scene& s, const Vec3& g) {
    goal_ = g;
    s.SetGoalMarker(g);
  }
  Vec3 goal_{0, 0.85, 0.1};
};

// ---------------------------------------------------------------------------------------------
// basketball: grasp a ball and put it into a hoop on a post; success: ball within 0.08 of the
// hoop's centre (Meta-World's threshold).
constexpr double kHoopZ = 0.25;

class Basketball : public ToolTask {
 public:
  std::string WorldXml() const override {
    // a square rim (inner half-width 0.06, so the closed fingers fit through) on a post behind it.
    // The ball's contact is stiffer than the default, in which the pads sink deep into a ball this
    // light, and it has some rolling friction, so that a ball knocked or dropped stays in reach.
    return R"(    <body name="basketball_ball" pos="0 0.6 0.025">
      <freejoint name="basketball_ball"/>
      <geom type="sphere" size="0.025" rgba="0.95 0.45 0.1 1" density="1000" friction="1.5 0.05 0.005" condim="6" solref="0.01 1" solimp="0.95 0.99 0.001"/>
    </body>
    <body name="basketball_hoop" pos="0 0.875 0">
      <geom type="box" pos="0 0.084 0.128" size="0.012 0.012 0.128" rgba="0.3 0.3 0.33 1"/>
      <geom type="box" pos="0 0.066 0.25" size="0.072 0.006 0.006" rgba="0.95 0.95 0.95 1"/>
      <geom type="box" pos="0 -0.066 0.25" size="0.072 0.006 0.006" rgba="0.95 0.95 0.95 1"/>
      <geom type="box" pos="-0.066 0 0.25" size="0.006 0.06 0.006" rgba="0.95 0.95 0.95 1"/>
      <geom type="box" pos="0.066 0 0.25" size="0.006 0.06 0.006" rgba="0.95 0.95 0.95 1"/>
    </body>
)";
  }
  void Bind(Scene& s) override {
    ball_ = s.Joint("basketball_ball");
    ball_body_ = s.Body("basketball_ball");
    hoop_ = s.Body("basketball_hoop");
  }
  void Reset(Scene& s, Rng& rng) override {
    Vec3 ball, hoop;
    do {
      ball = {rng.Uniform(-0.1, 0.1), rng.Uniform(0.6, 0.7), 0.025};
      hoop = {rng.Uniform(-0.1, 0.1), rng.Uniform(0.85, 0.9), 0.0};
    } while (DistXY(ball, hoop) < 0.15);
    s.SetFreePose(ball_, ball);
    s.SetBodyPos(hoop_, hoop);
    PlaceGoal(s, {hoop[0], hoop[1], kHoopZ});
  }
  ObjectState Objects(const Scene& s) const override { return BodyObjects(s, ball_body_); }
  bool Success(const Scene& s) const override { return Dist(s.BodyPos(ball_body_), goal_) < 0.08; }

 private:
  int ball_ = -1, ball_body_ = -1, hoop_ = -1;
};

std::vector<double> BasketballExpert(const StateView& o) {
  std::vector<double> a;
  if (Grasp(o, o.pos1, 0.05, &a)) return a;
  const Vec3& ball = o.pos1;
  const double high = o.goal[2] + 0.08;                                                 // ball bottom clears the rim
  if (DistXY(ball, o.goal) < 0.02) return Carry(o, ball, o.goal);                       // lower into the rim
  if (ball[2] > o.goal[2] + 0.05) return Carry(o, ball, {o.goal[0], o.goal[1], high});  // over the rim
  return Carry(o, ball, {ball[0], ball[1], high});                                      // straight up first
}

// ---------------------------------------------------------------------------------------------
// assembly / disassemble: a square nut (four walls round a 0.05 m hole, a handle sticking out
// towards the robot) and a peg (radius 0.012, 0.08 tall) fixed on the table. Assembly: carry the
// nut over the peg and lower it round it (success: nut centre within 0.02 xy of the peg and below
// 0.05). Disassemble: the nut starts on the peg; lift it off (success: nut centre above 0.14,
// its bottom 0.045 over the peg top).
constexpr double kPegTop = 0.08;
constexpr double kNutHalfZ = 0.015;
const Vec3 kNutGrip{0, -0.078, 0};  // handle grip point in the nut frame

class NutTask : public ToolTask {
 public:
  explicit NutTask(bool on_peg) : on_peg_(on_peg) {}
  std::string WorldXml() const override {
    return R"(    <body name="assembly_peg" pos="0 0.8 0">
      <geom type="cylinder" pos="0 0 0.04" size="0.012 0.04" rgba="0.2 0.55 0.25 1"/>
    </body>
    <body name="assembly_nut" pos="0 0.6 0.015">
      <freejoint name="assembly_nut"/>
      <geom type="box" pos="0 0.035 0" size="0.045 0.01 0.015" rgba="0.2 0.35 0.85 1" density="300"/>
      <geom type="box" pos="0 -0.035 0" size="0.045 0.01 0.015" rgba="0.2 0.35 0.85 1" density="300"/>
      <geom type="box" pos="0.035 0 0" size="0.01 0.025 0.015" rgba="0.2 0.35 0.85 1" density="300"/>
      <geom type="box" pos="-0.035 0 0" size="0.01 0.025 0.015" rgba="0.2 0.35 0.85 1" density="300"/>
      <geom type="box" pos="0 -0.075 0" size="0.015 0.03 0.015" rgba="0.85 0.8 0.2 1" density="300" friction="1.5 0.05 0.001" condim="4"/>
    </body>
)";
  }
  void Bind(Scene& s) override {
    nut_ = s.Joint("assembly_nut");
    nut_body_ = s.Body("assembly_nut");
    peg_ = s.Body("assembly_peg");
  }
  void Reset(Scene& s, Rng& rng) override {
    Vec3 nut, peg;
    if (on_peg_) {
      peg = {rng.Uniform(-0.1, 0.1), rng.Uniform(0.7, 0.8), 0.0};
      nut = {peg[0], peg[1], kNutHalfZ};
      PlaceGoal(s, {peg[0], peg[1], 0.17});
    } else {
      do {
        nut = {rng.Uniform(-0.05, 0.05), rng.Uniform(0.6, 0.65), kNutHalfZ};
        peg = {rng.Uniform(-0.1, 0.1), rng.Uniform(0.75, 0.85), 0.0};
      } while (DistXY(nut, peg) < 0.15);
      PlaceGoal(s, {peg[0], peg[1], kPegTop});
    }
    s.SetBodyPos(peg_, peg);
    s.SetFreePose(nut_, nut);
  }
  ObjectState Objects(const Scene& s) const override { return BodyObjects(s, nut_body_); }
  bool Success(const Scene& s) const override {
    const Vec3 nut = s.BodyPos(nut_body_);
    if (on_peg_) return nut[2] > 0.14;
    return DistXY(nut, goal_) < 0.02 && nut[2] < 0.05;
  }

 private:
  bool on_peg_;
  int nut_ = -1, nut_body_ = -1, peg_ = -1;
};

std::vector<double> AssemblyExpert(const StateView& o) {
  std::vector<double> a;
  const Vec3& nut = o.pos1;
  if (Grasp(o, PointOn(nut, o.quat1, kNutGrip), 0.03, &a)) return a;
  const double lift = kPegTop + kNutHalfZ + 0.04;  // nut bottom 0.04 over the peg top
  const double dxy = DistXY(nut, o.goal);
  // lower once centred (0.013 clearance; once round the peg it stays centred)
  if (dxy < 0.012 || (nut[2] < kPegTop + 0.03 && dxy < 0.02)) return Carry(o, nut, {o.goal[0], o.goal[1], 0.02});
  if (nut[2] > lift - 0.015) return Carry(o, nut, {o.goal[0], o.goal[1], lift});
  return Carry(o, nut, {nut[0], nut[1], lift});  // straight up first
}

std::vector<double> DisassembleExpert(const StateView& o) {
  std::vector<double> a;
  const Vec3& nut = o.pos1;
  if (Grasp(o, PointOn(nut, o.quat1, kNutGrip), 0.03, &a)) return a;
  return Carry(o, nut, Add(o.goal, {0, 0, 0.01}));  // straight up the peg
}

// ---------------------------------------------------------------------------------------------
// peg-insert-side / peg-unplug-side: a square peg (0.03 x 0.16, lying along y) and a block with
// a 0.05 x 0.05 hole, 0.12 deep, opening towards the robot at height 0.1. Insert: grasp the peg
// near its back end, line it up with the hole and push it in along +y (success: peg tip within
// 0.07 of a point 0.09 inside the hole, Meta-World's threshold). Unplug: the peg starts 0.09 deep
// in the hole; pull it out along -y (success: peg centre within 0.05 of a point 0.15 out, i.e.
// pulled out at least 0.1, tip clear of the hole).
constexpr double kHoleZ = 0.1;
const Vec3 kPegTip{0, 0.08, 0};
const Vec3 kPegGrip{0, -0.05, 0};  // back part, so the palm stays clear of the block

class PegSideTask : public ToolTask {
 public:
  explicit PegSideTask(bool inserted) : inserted_(inserted) {}
  std::string WorldXml() const override {
    // the block (origin: the hole's entrance at table height) as five boxes round the hole
    return R"(    <body name="pegside_block" pos="0 0.85 0">
      <geom type="box" pos="0 0.07 0.0375" size="0.08 0.07 0.0375" rgba="0.35 0.45 0.7 1"/>
      <geom type="box" pos="0 0.07 0.1425" size="0.08 0.07 0.0175" rgba="0.35 0.45 0.7 1"/>
      <geom type="box" pos="-0.0525 0.07 0.1" size="0.0275 0.07 0.025" rgba="0.35 0.45 0.7 1"/>
      <geom type="box" pos="0.0525 0.07 0.1" size="0.0275 0.07 0.025" rgba="0.35 0.45 0.7 1"/>
      <geom type="box" pos="0 0.13 0.1" size="0.025 0.01 0.025" rgba="0.35 0.45 0.7 1"/>
    </body>
    <body name="pegside_peg" pos="0 0.55 0.015">
      <freejoint name="pegside_peg"/>
      <geom type="box" size="0.015 0.08 0.015" rgba="0.2 0.75 0.3 1" density="400" friction="1.5 0.05 0.001" condim="4"/>
    </body>
)";
  }
  void Bind(Scene& s) override {
    peg_ = s.Joint("pegside_peg");
    peg_body_ = s.Body("pegside_peg");
    block_ = s.Body("pegside_block");
  }
  void Reset(Scene& s, Rng& rng) override {
    if (inserted_) {
      const Vec3 block{rng.Uniform(-0.1, 0.1), rng.Uniform(0.75, 0.85), 0.0};
      // resting on the hole's floor (z 0.075), tip 0.09 deep
      const Vec3 peg{block[0], block[1] + 0.09 - kPegTip[1], 0.09};
      s.SetBodyPos(block_, block);
      s.SetFreePose(peg_, peg);
      PlaceGoal(s, Add(peg, {0, -0.15, 0}));
    } else {
      Vec3 block, peg;
      do {
        block = {rng.Uniform(-0.1, 0.1), rng.Uniform(0.8, 0.85), 0.0};
        peg = {rng.Uniform(-0.1, 0.1), rng.Uniform(0.5, 0.6), 0.015};
      } while (DistXY(block, peg) < 0.15);
      s.SetBodyPos(block_, block);
      s.SetFreePose(peg_, peg);
      PlaceGoal(s, {block[0], block[1] + 0.09, kHoleZ});
    }
  }
  ObjectState Objects(const Scene& s) const override { return BodyObjects(s, peg_body_); }
  bool Success(const Scene& s) const override {
    const Vec3 peg = s.BodyPos(peg_body_);
    if (inserted_) return Dist(peg, goal_) < 0.05;
    return Dist(PointOn(peg, s.BodyQuat(peg_body_), kPegTip), goal_) < 0.07;
  }

 private:
  bool inserted_;
  int peg_ = -1, peg_body_ = -1, block_ = -1;
};

std::vector<double> PegInsertExpert(const StateView& o) {
  std::vector<double> a;
  if (Grasp(o, PointOn(o.pos1, o.quat1, kPegGrip), 0.03, &a)) return a;
  const Vec3 tip = PointOn(o.pos1, o.quat1, kPegTip);
  const double entrance = o.goal[1] - 0.09;
  const bool aligned = std::abs(tip[0] - o.goal[0]) < 0.01 && std::abs(tip[2] - o.goal[2]) < 0.01;
  if (aligned || tip[1] > entrance - 0.01) return Carry(o, tip, Add(o.goal, {0, 0.01, 0}));  // push in
  return Carry(o, tip, {o.goal[0], entrance - 0.03, o.goal[2]});  // line up in front of the hole
}

std::vector<double> PegUnplugExpert(const StateView& o) {
  std::vector<double> a;
  if (Grasp(o, PointOn(o.pos1, o.quat1, kPegGrip), 0.03, &a)) return a;
  return Carry(o, o.pos1, o.goal);
}

// ---------------------------------------------------------------------------------------------
// hammer: a hammer (handle along y, head across it at the far end) and a nail sticking 0.06 out
// of a block towards the robot on a slide joint with dry friction. Grasp the handle, line the
// head up with the nail and drive it in (success: nail within 0.02 of fully in).
constexpr double kNailZ = 0.08;
constexpr double kNailTravel = 0.06;
const Vec3 kHammerGrip{0, 0.02, 0};
const Vec3 kHammerFace{0, 0.136, 0.005};  // centre of the head's striking face

class Hammer : public ToolTask {
 public:
  std::string WorldXml() const override {
    return R"(    <body name="hammer_block" pos="0 0.85 0">
      <geom type="box" pos="0 0.04 0.06" size="0.06 0.04 0.06" rgba="0.7 0.5 0.3 1"/>
      <body name="hammer_nail" pos="0 0 0.08">
        <joint name="hammer_nail" type="slide" axis="0 1 0" range="0 0.06" damping="5" frictionloss="2"/>
        <geom type="cylinder" fromto="0 -0.06 0 0 0.02 0" size="0.006" rgba="0.75 0.75 0.8 1"/>
        <geom name="hammer_nailhead" type="cylinder" fromto="0 -0.066 0 0 -0.06 0" size="0.02" rgba="0.85 0.15 0.15 1"/>
      </body>
    </body>
    <body name="hammer" pos="0 0.5 0.015">
      <freejoint name="hammer"/>
      <geom type="box" size="0.015 0.1 0.015" rgba="0.55 0.35 0.15 1" density="200" friction="1.5 0.05 0.001" condim="4"/>
      <geom type="box" pos="0 0.118 0.005" size="0.04 0.018 0.02" rgba="0.2 0.2 0.25 1" density="400"/>
    </body>
)";
  }
  std::string ExtraXml() const override {
    // the nail runs inside the block (parent-child filtering does not apply: the static block
    // counts as the world)
    return R"(  <contact>
    <exclude body1="hammer_block" body2="hammer_nail"/>
  </contact>
)";
  }
  void Bind(Scene& s) override {
    hammer_ = s.Joint("hammer");
    hammer_body_ = s.Body("hammer");
    block_ = s.Body("hammer_block");
    nail_ = s.Joint("hammer_nail");
    nail_body_ = s.Body("hammer_nail");
    nail_head_ = s.Geom("hammer_nailhead");
  }
  void Reset(Scene& s, Rng& rng) override {
    const Vec3 hammer{rng.Uniform(-0.1, 0.1), rng.Uniform(0.45, 0.55), 0.015};
    const Vec3 block{rng.Uniform(-0.1, 0.1), rng.Uniform(0.8, 0.85), 0.0};
    s.SetFreePose(hammer_, hammer);
    s.SetBodyPos(block_, block);
    s.SetQpos(nail_, 0.0);
    PlaceGoal(s, {block[0], block[1] - 0.063 + kNailTravel, kNailZ});  // nail head fully in
  }
  ObjectState Objects(const Scene& s) const override {
    ObjectState o;
    o.pos1 = s.BodyPos(hammer_body_);
    o.quat1 = s.BodyQuat(hammer_body_);
    o.pos2 = s.GeomPos(nail_head_);
    o.quat2 = s.BodyQuat(nail_body_);
    return o;
  }
  bool Success(const Scene& s) const override { return s.Qpos(nail_) > kNailTravel - 0.02; }

 private:
  int hammer_ = -1, hammer_body_ = -1, block_ = -1, nail_ = -1, nail_body_ = -1, nail_head_ = -1;
};

std::vector<double> HammerExpert(const StateView& o) {
  std::vector<double> a;
  if (Grasp(o, PointOn(o.pos1, o.quat1, kHammerGrip), 0.03, &a)) return a;
  const Vec3 face = PointOn(o.pos1, o.quat1, kHammerFace);
  const Vec3& nail = o.pos2;
  const bool aligned = std::abs(face[0] - nail[0]) < 0.015 && std::abs(face[2] - nail[2]) < 0.012;
  if (aligned && face[1] > nail[1] - 0.06) return Carry(o, face, Add(o.goal, {0, 0.02, 0}));  // drive it in
  return Carry(o, face, Add(nail, {0, -0.05, 0}));  // head in front of the nail
}

// ---------------------------------------------------------------------------------------------
// stick-push / stick-pull: a stick (0.03 x 0.28, lying along y) and a thermos (cylinder r 0.04,
// 0.1 tall) that slides on the table with friction 0.5, so that it slides rather than rocks (an
// explicit contact pair: MuJoCo takes the larger of two geoms' frictions, and the table's is 1).
// Push: the thermos is pushed with the stick's tip to a goal further away (success: within 0.08
// xy). Pull: the stick has a hook at its tip; reach over the thermos, lower the hook behind it and
// pull it towards the robot (success: within 0.08 xy of the goal).
constexpr double kThermosR = 0.04;
const Vec3 kStickGrip{0, -0.03, 0};  // near the centre of mass: a long lever pitches the stick
const Vec3 kStickTip{0, 0.14, 0};
const Vec3 kStickHook{0.06, 0.13, 0};  // centre of the pull stick's hook
constexpr double kStickZ = 0.02;       // stick centre height while pushing / pulling

class StickTask : public ToolTask {
 public:
  explicit StickTask(bool pull) : pull_(pull) {}
  std::string WorldXml() const override {
    std::string xml = R"(    <body name="stick" pos="0 0.52 0.015">
      <freejoint name="stick"/>
      <geom type="box" size="0.015 0.14 0.015" rgba="0.85 0.7 0.3 1" density="200" friction="1.5 0.05 0.001" condim="4"/>
)";
    if (pull_)
      xml += R"(      <geom type="box" pos="0.06 0.13 0" size="0.045 0.01 0.015" rgba="0.85 0.7 0.3 1" density="200"/>
)";
    xml += R"(    </body>
    <body name="stick_thermos" pos="0 0.75 0.05">
      <freejoint name="stick_thermos"/>
      <geom name="stick_thermos" type="cylinder" size="0.04 0.05" rgba="0.2 0.5 0.85 1" density="300"/>
      <geom type="cylinder" pos="0 0 0.055" size="0.025 0.005" rgba="0.15 0.15 0.18 1" contype="0" conaffinity="0"/>
    </body>
)";
    return xml;
  }
  std::string ExtraXml() const override {
    return R"(  <contact>
    <exclude body1="world" body2="stick_thermos"/>
    <pair geom1="stick_thermos" geom2="table" condim="3" friction="0.5 0.5 0.005 0.0001 0.0001"/>
  </contact>
)";
  }
  void Bind(Scene& s) override {
    stick_ = s.Joint("stick");
    stick_body_ = s.Body("stick");
    thermos_ = s.Joint("stick_thermos");
    thermos_body_ = s.Body("stick_thermos");
  }
  void Reset(Scene& s, Rng& rng) override {
    Vec3 stick, thermos, goal;
    if (pull_) {
      stick = {rng.Uniform(-0.2, -0.1), rng.Uniform(0.5, 0.55), 0.015};
      thermos = {rng.Uniform(-0.05, 0.05), rng.Uniform(0.78, 0.82), 0.05};
      goal = {thermos[0], rng.Uniform(0.58, 0.62), 0.05};
    } else {
      stick = {rng.Uniform(-0.05, 0.05), rng.Uniform(0.45, 0.5), 0.015};
      thermos = {rng.Uniform(-0.05, 0.05), rng.Uniform(0.72, 0.75), 0.05};
      goal = {thermos[0] + rng.Uniform(-0.06, 0.06), rng.Uniform(0.88, 0.92), 0.05};
    }
    s.SetFreePose(stick_, stick);
    s.SetFreePose(thermos_, thermos);
    PlaceGoal(s, goal);
  }
  ObjectState Objects(const Scene& s) const override { return BodyObjects(s, stick_body_, thermos_body_); }
  bool Success(const Scene& s) const override { return DistXY(s.BodyPos(thermos_body_), goal_) < 0.08; }

 private:
  bool pull_;
  int stick_ = -1, stick_body_ = -1, thermos_ = -1, thermos_body_ = -1;
};

std::vector<double> StickPushExpert(const StateView& o) {
  std::vector<double> a;
  if (Grasp(o, PointOn(o.pos1, o.quat1, kStickGrip), 0.03, &a)) return a;
  const Vec3 tip = PointOn(o.pos1, o.quat1, kStickTip);
  const Vec3& th = o.pos2;
  // push direction (xy) and the tip's place on the thermos' far side from the goal
  Vec3 dir = Sub(o.goal, th);
  dir[2] = 0;
  const double n = std::max(1e-6, std::hypot(dir[0], dir[1]));
  dir = Scale(dir, 1.0 / n);
  const double contact = kThermosR + 0.01;  // tip to thermos centre when pushing, with a margin
  const Vec3 d = Sub(th, tip);
  const double along = d[0] * dir[0] + d[1] * dir[1];
  const double lateral = -d[0] * dir[1] + d[1] * dir[0];
  if (along > contact - 0.015 && along < contact + 0.04 && std::abs(lateral) < 0.012) {
    const Vec3 end = Sub(o.goal, Scale(dir, contact - 0.01));
    return CarrySlowly(o, tip, {end[0], end[1], kStickZ});
  }
  const Vec3 pre = Sub(th, Scale(dir, contact + 0.03));
  return Carry(o, tip, {pre[0], pre[1], kStickZ});
}

std::vector<double> StickPullExpert(const StateView& o) {
  std::vector<double> a;
  if (Grasp(o, PointOn(o.pos1, o.quat1, kStickGrip), 0.03, &a)) return a;
  const Vec3 hook = PointOn(o.pos1, o.quat1, kStickHook);
  const Vec3& th = o.pos2;
  // the hook 0.02 behind the thermos, the shaft 0.015 clear of its left side
  const Vec3 behind{th[0] - 0.01, th[1] + kThermosR + 0.03, kStickZ};
  const double high = 0.16;  // stick bottom over the thermos top
  if (hook[1] > th[1] + 0.03 && std::abs(hook[0] - behind[0]) < 0.02 && hook[2] < 0.05)
    return CarrySlowly(o, hook, {o.goal[0] - 0.01, o.goal[1] + kThermosR + 0.005, kStickZ});  // pull
  if (DistXY(hook, behind) < 0.018) return Carry(o, hook, behind);                            // lower
  if (hook[2] > high - 0.02) return Carry(o, hook, {behind[0], behind[1], high});             // over the thermos
  return Carry(o, hook, {hook[0], hook[1], high});                                            // straight up first
}

template <typename T, typename... Args>
std::unique_ptr<Task> Make(Args... args) {
  return std::unique_ptr<Task>(new T(args...));
}

template <FunctionExpert::Fn kFn>
std::unique_ptr<Expert> MakeExpert() {
  return std::unique_ptr<Expert>(new FunctionExpert(kFn));
}

}  // namespace

void AddToolTasks(std::vector<TaskEntry>* out) {
  out->push_back({"basketball", "grasp a ball and put it into the hoop", [] { return Make<Basketball>(); },
                  MakeExpert<BasketballExpert>});
  out->push_back({"assembly", "grasp a nut by its handle and put it over a peg", [] { return Make<NutTask>(false); },
                  MakeExpert<AssemblyExpert>});
  out->push_back({"disassemble", "grasp a nut by its handle and lift it off a peg", [] { return Make<NutTask>(true); },
                  MakeExpert<DisassembleExpert>});
  out->push_back({"peg-insert-side", "grasp a peg and insert it sideways into a hole in a block",
                  [] { return Make<PegSideTask>(false); }, MakeExpert<PegInsertExpert>});
  out->push_back({"peg-unplug-side", "grasp a peg stuck sideways in a block and pull it out",
                  [] { return Make<PegSideTask>(true); }, MakeExpert<PegUnplugExpert>});
  out->push_back({"hammer", "grasp a hammer and drive a nail into a block with it", [] { return Make<Hammer>(); },
                  MakeExpert<HammerExpert>});
  out->push_back({"stick-push", "grasp a stick and push a thermos to the goal with it",
                  [] { return Make<StickTask>(false); }, MakeExpert<StickPushExpert>});
  out->push_back({"stick-pull", "grasp a hooked stick and pull a thermos towards the robot with it",
                  [] { return Make<StickTask>(true); }, MakeExpert<StickPullExpert>});
}

}  // namespace plex::envs::sawyer
