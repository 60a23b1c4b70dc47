// PickPlace{Bread,Can,Milk,Cereal}: Robosuite's PickPlaceSingle. Two bins with low walls stand
// on the table, bin1 to the robot's right and bin2 to its left; one object starts in bin1 at a
// uniformly random position (its footprint inside the bin) and yaw. Bin2 is split into four
// quadrants, one per object in Robosuite's order (milk: near right, bread: far right, cereal:
// near left, can: far left, seen from the robot); the object's quadrant carries a green floor
// patch so the images show the goal. Success (Robosuite's not_in_bin, and resting): the
// object's centre lies inside its quadrant in x and y, less than 0.1 m above the bin floor,
// and the gripper no longer holds it.
//
// Objects (primitive shapes, Robosuite-like sizes): bread a flat box (half 0.045 x 0.030 x
// 0.020), can a cylinder (r 0.033, half height 0.040), milk a tall box (half 0.025 x 0.025 x
// 0.050), cereal a tall box (half 0.040 x 0.018 x 0.060, grasped across its thin side).
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>

#include "envs/panda/human.h"
#include "envs/panda/tasks.h"

namespace plex::envs::panda {
namespace {

// Bins: both 0.56 m in front of the robot base (Robosuite: 0.6 m, bin centres at x 0.1 with
// the base at -0.5), 0.21 m either side of its axis, smaller than Robosuite's 0.39 x 0.49 m so
// that every quadrant is well within the arm's reach with the gripper pointing down.
constexpr double kTableTop = 0.8;
constexpr double kBinX = 0.0;
constexpr double kBin1Y = -0.21, kBin2Y = 0.21;
constexpr double kBinHalfX = 0.13, kBinHalfY = 0.17;  // interior half extents
constexpr double kFloorHalf = 0.005;                  // bin floor plate half thickness
constexpr double kWallHalf = 0.006;                   // wall half thickness
constexpr double kWallHeight = 0.05;                  // walls rise this far above the bin floor
constexpr double kFloorTop = kTableTop + 2 * kFloorHalf;
constexpr double kWallTop = kFloorTop + kWallHeight;
// Robosuite's success band: the object's centre less than 0.1 m above the bin floor.
constexpr double kInBinHeight = 0.1;
// The gripper: finger pads reach 1.5 cm past the tcp, the palm's underside is 3.5 cm above it.
constexpr double kTipBelowTcp = 0.015;
constexpr double kPalmAboveTcp = 0.035;

enum class Shape { kBox, kCylinder };

struct ObjectSpec {
  Shape shape;
  Vec3 half;  // box half extents; a cylinder's (radius, radius, half height)
  double mass;
  const char* rgba;
  int quadrant;  // Robosuite's object index: 0 milk, 1 bread, 2 cereal, 3 can
};

const ObjectSpec kBread{Shape::kBox, {0.045, 0.030, 0.020}, 0.09, "0.80 0.55 0.25 1", 1};
const ObjectSpec kCan{Shape::kCylinder, {0.033, 0.033, 0.040}, 0.12, "0.80 0.10 0.10 1", 3};
const ObjectSpec kMilk{Shape::kBox, {0.025, 0.025, 0.050}, 0.15, "0.95 0.95 0.95 1", 0};
const ObjectSpec kCereal{Shape::kBox, {0.040, 0.018, 0.060}, 0.10, "0.95 0.70 0.10 1", 2};

// The centre of an object's quadrant of bin2 (Robosuite's target_bin_placements): indices 0
// and 2 take the half nearer the robot (low x), 0 and 1 the right half (low y).
Vec3 QuadrantCentre(int q) {
  const double x = kBinX + (q == 0 || q == 2 ? -0.5 : 0.5) * kBinHalfX;
  const double y = kBin2Y + (q < 2 ? -0.5 : 0.5) * kBinHalfY;
  return {x, y, kFloorTop};
}

bool InQuadrant(const Vec3& p, int q) {
  const Vec3 c = QuadrantCentre(q);
  return std::abs(p[0] - c[0]) < 0.5 * kBinHalfX && std::abs(p[1] - c[1]) < 0.5 * kBinHalfY && p[2] > kFloorTop &&
         p[2] < kFloorTop + kInBinHeight;
}

Quat Conj(const Quat& q) { return {q[0], -q[1], -q[2], -q[3]}; }

Quat Mul(const Quat& a, const Quat& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3], a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1], a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}

// One bin: a floor plate and four walls, static, centred at (x, y) on the table.
std::string BinXml(const char* name, double x, double y, const char* floor_rgba) {
  const double ox = kBinHalfX + kWallHalf, oy = kBinHalfY + kWallHalf;  // wall centre lines
  const double wz = kTableTop + 0.5 * (kWallTop - kTableTop), wh = 0.5 * (kWallTop - kTableTop);
  return Fmt(R"(    <body name="%s" pos="%.4f %.4f 0">
      <geom name="%s_floor" type="box" pos="0 0 %.4f" size="%.4f %.4f %.4f" rgba="%s"/>
      <geom type="box" pos="%.4f 0 %.4f" size="%.4f %.4f %.4f" rgba="0.30 0.22 0.14 1"/>
      <geom type="box" pos="%.4f 0 %.4f" size="%.4f %.4f %.4f" rgba="0.30 0.22 0.14 1"/>
      <geom type="box" pos="0 %.4f %.4f" size="%.4f %.4f %.4f" rgba="0.30 0.22 0.14 1"/>
      <geom type="box" pos="0 %.4f %.4f" size="%.4f %.4f %.4f" rgba="0.30 0.22 0.14 1"/>
    </body>
)",
             name, x, y, name, kTableTop + kFloorHalf, ox + kWallHalf, oy + kWallHalf, kFloorHalf, floor_rgba,  //
             ox, wz, kWallHalf, oy + kWallHalf, wh,                                                             //
             -ox, wz, kWallHalf, oy + kWallHalf, wh,                                                            //
             oy, wz, ox + kWallHalf, kWallHalf, wh,                                                             //
             -oy, wz, ox + kWallHalf, kWallHalf, wh);
}

class PickPlaceTask : public Task {
 public:
  explicit PickPlaceTask(const ObjectSpec& spec) : spec_(spec) {}

  TaskInfo Info() const override {
    TaskInfo info;
    info.table_half_y = 0.45;  // the bins reach 0.39 m either side
    return info;
  }
  std::string WorldXml() const override {
    std::string xml = BinXml("bin1", kBinX, kBin1Y, "0.50 0.38 0.26 1");
    xml += BinXml("bin2", kBinX, kBin2Y, "0.50 0.38 0.26 1");
    // the target quadrant: a green patch on bin2's floor (visual only)
    const Vec3 c = QuadrantCentre(spec_.quadrant);
    xml += Fmt(
        R"(    <geom name="target_patch" type="box" pos="%.4f %.4f %.4f" size="%.4f %.4f 0.0005" rgba="0.20 0.70 0.30 1" contype="0" conaffinity="0"/>
)",
        c[0], c[1], kFloorTop + 0.0005, 0.5 * kBinHalfX - 0.006, 0.5 * kBinHalfY - 0.006);
    const Vec3& h = spec_.half;
    std::string geoms;
    if (spec_.shape == Shape::kBox) {
      geoms = Fmt(R"(      <geom name="object" type="box" size="%.4f %.4f %.4f" mass="%.3f" rgba="%s"/>
)",
                  h[0], h[1], h[2], spec_.mass, spec_.rgba);
    } else {
      // MuJoCo's cylinder-box contacts are unreliable (a can set down on the bin floor sinks
      // through it): the can shows as a cylinder and collides as a regular octagonal prism,
      // the union of four boxes (each supplies two opposite sides), its corners on the circle
      const double a = h[0] * std::cos(kPi / 8), b = a * std::tan(kPi / 8);  // half width, half side
      geoms = Fmt(
          R"(      <geom name="object" type="cylinder" size="%.4f %.4f" mass="%.3f" rgba="%s" contype="0" conaffinity="0"/>
)",
          h[0], h[2], spec_.mass, spec_.rgba);
      for (const char* yaw : {"0", "0.785398"}) {
        geoms += Fmt(R"(      <geom type="box" size="%.4f %.4f %.4f" euler="0 0 %s" mass="0" rgba="0 0 0 0"/>
      <geom type="box" size="%.4f %.4f %.4f" euler="0 0 %s" mass="0" rgba="0 0 0 0"/>
)",
                     a, b, h[2], yaw, b, a, h[2], yaw);
      }
    }
    xml += Fmt(R"(    <body name="object" pos="%.4f %.4f 1">
      <freejoint name="object_joint"/>
%s    </body>
)",
               kBinX, kBin1Y, geoms.c_str());
    return xml;
  }
  void Bind(Scene& s) override {
    object_ = s.Body("object");
    joint_ = s.Joint("object_joint");
    tcp_ = s.Site("tcp");
  }
  void Reset(Scene& s, Rng& rng) override {
    // Robosuite's sampler: anywhere in bin1 with the object's footprint radius inside the walls;
    // here also room for an open finger (half the 8 cm gap plus the 1 cm pad) on every side
    const double r = std::max(std::hypot(spec_.half[0], spec_.half[1]), 0.05) + 0.005;
    const Vec3 p{kBinX + rng.Uniform(-(kBinHalfX - r), kBinHalfX - r),
                 kBin1Y + rng.Uniform(-(kBinHalfY - r), kBinHalfY - r), kFloorTop + spec_.half[2] + 0.002};
    s.SetFreePose(joint_, p, YawQuat(rng.Uniform(-kPi, kPi)));
    rel_quat_set_ = false;
  }
  int ObjectDim() const override { return 17; }
  // object_pos (3), object_quat (4, x y z w), object_to_eef_pos (3) and object_to_eef_quat (4,
  // x y z w): the object's pose in the gripper frame as Robosuite's; target quadrant centre (3)
  std::vector<double> Objects(const Scene& s) const override {
    std::vector<double> o;
    AppendPose(s, object_, &o);
    const mjtNum* r = s.data()->site_xmat + 9 * tcp_;  // columns: the gripper axes in world
    const Vec3 d = Sub(s.BodyPos(object_), s.SitePos(tcp_));
    for (int i = 0; i < 3; ++i) o.push_back(r[i] * d[0] + r[3 + i] * d[1] + r[6 + i] * d[2]);
    mjtNum qe[4];
    mju_mat2Quat(qe, r);
    Quat q = Mul(Conj({qe[0], qe[1], qe[2], qe[3]}), s.BodyQuat(object_));
    // a quaternion and its negation are one rotation: keep the sign continuous in an episode
    // (the gripper points down, so the relative rotation sits near a half turn, where
    // mju_mat2Quat's sign choice flips)
    const double dot = q[0] * rel_quat_[0] + q[1] * rel_quat_[1] + q[2] * rel_quat_[2] + q[3] * rel_quat_[3];
    if (rel_quat_set_ ? dot < 0 : *std::max_element(q.begin(), q.end(), [](double a, double b) {
          return std::abs(a) < std::abs(b);
        }) < 0)
      for (auto& v : q) v = -v;
    rel_quat_ = q;
    rel_quat_set_ = true;
    o.insert(o.end(), {q[1], q[2], q[3], q[0]});
    const Vec3 c = QuadrantCentre(spec_.quadrant);
    o.insert(o.end(), c.begin(), c.end());
    return o;
  }
  bool Success(const Scene& s) const override {
    return InQuadrant(s.BodyPos(object_), spec_.quadrant) && !Grasping(s, object_);
  }

 private:
  ObjectSpec spec_;
  int object_ = -1, joint_ = -1, tcp_ = -1;
  // sign continuity of object_to_eef_quat (observation state, reset with the episode)
  mutable Quat rel_quat_{1, 0, 0, 0};
  mutable bool rel_quat_set_ = false;
};

// How to take hold of the object as it lies now: where the tcp goes and the finger axis.
struct Grasp {
  Vec3 point;     // tcp target
  double yaw;     // finger axis direction about world z (modulo pi)
  double bottom;  // the object's lowest point below its centre (metres, positive)
};

// For a box (or a cylinder) resting on any face: the local axis nearest world z is vertical;
// the fingers close along the thinner horizontal one; the tcp sits at the centre's height, or
// higher where the palm would hit a tall object's top, and high enough that the pads clear the floor.
Grasp PlanGrasp(const ObjectSpec& spec, const Vec3& pos, const Quat& quat, double gripper_yaw) {
  Vec3 axes[3];
  for (int i = 0; i < 3; ++i) {
    Vec3 e{0, 0, 0};
    e[i] = 1;
    axes[i] = Rotate(quat, e);
  }
  int up = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(axes[i][2]) > std::abs(axes[up][2])) up = i;
  const double half_z = spec.half[up];
  Grasp g;
  g.bottom = half_z;
  const int a = (up + 1) % 3, b = (up + 2) % 3;
  const int across = spec.half[a] <= spec.half[b] ? a : b;
  g.yaw = std::atan2(axes[across][1], axes[across][0]);
  if (spec.shape == Shape::kCylinder) {
    if (up == 2) {
      g.yaw = gripper_yaw;  // upright: any direction across the can
    } else {
      const Vec3& ax = axes[2];  // lying: close across the can's axis
      g.yaw = std::atan2(ax[0], -ax[1]);
    }
  }
  const double z = pos[2] + std::max(0.0, half_z - kPalmAboveTcp + 0.01);
  g.point = {pos[0], pos[1], std::max(z, pos[2] - half_z + kTipBelowTcp + 0.003)};
  return g;
}

class PickPlaceExpert : public HumanLikeExpert {
 public:
  explicit PickPlaceExpert(const ObjectSpec& spec) : spec_(spec) {}

 protected:
  enum Phase { kApproach, kDescend, kClose, kLift, kCarry, kLower, kRelease, kRetreat };

  void OnReset() override {
    phase_ = kApproach, timer_ = 0, stall_ = 0, last_opening_ = 1, last_z_ = 0;
    // where in the quadrant this operator aims, and how high they carry
    place_offset_ = {rng().Uniform(-0.025, 0.025), rng().Uniform(-0.035, 0.035), 0};
    carry_clearance_ = rng().Uniform(0.02, 0.08);
    release_height_ = rng().Uniform(0.003, 0.012);
  }

  Intent Plan(const StateView& s) override {
    Intent in;
    const Vec3 obj = s.Obj(0);
    const Quat oq = s.ObjQuat(3);
    const Vec3 target = Add(s.Obj(14), place_offset_);
    const Grasp g = PlanGrasp(spec_, obj, oq, GripperYaw(s.eef_quat));
    KeepDown(s.eef_quat, 4.0, &in);
    // a tip over the object's top only once the pads are clear of the walls
    const double safe_z = std::max(g.point[2] + traits().hover, kWallTop + kTipBelowTcp + 0.03);
    ++timer_;
    switch (phase_) {
      case kApproach: {  // above the object, via the operator's lateral offset while far
        const double far = DistXY(s.eef, g.point);
        Vec3 aim{g.point[0], g.point[1], safe_z};
        if (far > 0.06) aim = Add(aim, traits().approach);
        MoveTo(s.eef, aim, far < 0.03 ? AlignGain() : 15.0, &in);
        YawTo(s.eef_quat, g.yaw, 2.0, &in);
        in.action[6] = -1;
        in.fine = far < 0.03;  // lining up over the object
        const double yaw_err = std::abs(WrapAngle(2 * (g.yaw - GripperYaw(s.eef_quat)))) / 2;
        if (far < 0.012 && std::abs(s.eef[2] - aim[2]) < 0.03 && yaw_err < 0.12 && s.opening > 0.9) Enter(kDescend);
        break;
      }
      case kDescend: {  // down; a misjudged target is noticed and corrected near the top
        const double top = obj[2] + g.bottom;
        const bool close = s.eef[2] - kTipBelowTcp < top + 0.025;
        Vec3 aim = close ? g.point : Add(g.point, traits().misjudge);
        aim[2] = g.point[2] - 0.003;
        // near the top the operator lines the fingers up before going further down
        const bool aligning = close && s.eef[2] - kTipBelowTcp > top - 0.005 && DistXY(s.eef, g.point) > 0.005;
        if (aligning) aim[2] = s.eef[2];
        MoveTo(s.eef, aim, AlignGain(), &in);
        in.action[2] = std::clamp(12.0 * (aim[2] - s.eef[2]), -1.0, 1.0);
        YawTo(s.eef_quat, g.yaw, 2.0, &in);
        in.action[6] = -1;
        in.fine = true;
        // a finger resting on the object's top (or a wall) stops the descent: lift and retry
        stall_ = !aligning && s.eef[2] - aim[2] > 0.005 && last_z_ - s.eef[2] < 0.001 ? stall_ + 1 : 0;
        if (Dist(s.eef, g.point) < 0.01) Enter(kClose);
        if (stall_ > 12 || timer_ > 150 || DistXY(s.eef, g.point) > 0.05) Enter(kApproach);
        break;
      }
      case kClose: {  // close until the fingers stop (the operator may hesitate first)
        in.action[6] = 1;
        in.fine = true;
        const bool settled = s.opening < 0.97 && std::abs(s.opening - last_opening_) < 0.003;
        if (timer_ >= 3 && settled) {
          // closed on nothing: open and try again; else note where the object sits in the hand
          if (s.opening < 0.1) {
            Enter(kApproach);
          } else {
            held_ = Sub(obj, s.eef);
            Enter(kLift);
          }
        } else if (timer_ > 30) {
          Enter(kApproach);
        }
        break;
      }
      case kLift:
      case kCarry:
      case kLower: {
        in.action[6] = 1;
        // slipped or dropped: let go and pick it up again wherever it lies
        if (Dist(Sub(obj, s.eef), held_) > 0.03 || s.opening < 0.05) {
          Enter(kApproach);
          break;
        }
        const double bottom = obj[2] - g.bottom;
        const double carry_z = s.eef[2] + (kWallTop + carry_clearance_ - bottom);
        if (phase_ == kLift) {  // straight up until the object clears the walls
          MoveTo(s.eef, {s.eef[0], s.eef[1], carry_z}, 15.0, &in);
          if (bottom > kWallTop + 0.015) Enter(kCarry);
        } else if (phase_ == kCarry) {  // across to the quadrant, via the lateral offset while far
          const double far = DistXY(obj, target);
          Vec3 aim = Add(s.eef, Sub(target, obj));
          aim[2] = carry_z;
          if (far > 0.08) aim = Add(aim, traits().approach);
          MoveTo(s.eef, aim, 15.0, &in);
          if (far < 0.02) Enter(kLower);
        } else {  // down until the object is just above the floor
          Vec3 aim = Add(s.eef, Sub(target, obj));
          aim[2] = s.eef[2] + (kFloorTop - 0.002 - bottom);
          MoveTo(s.eef, aim, 12.0, &in);
          in.fine = true;
          if (bottom < kFloorTop + release_height_ || timer_ > 60) Enter(kRelease);
        }
        break;
      }
      case kRelease:  // open fully before moving, so the pads do not drag the object along
        in.action[6] = -1;
        in.fine = true;
        if (s.opening > 0.97 || timer_ > 30) Enter(kRetreat);
        break;
      default: {  // up and away; if the object ended up outside its quadrant, go again
        MoveTo(s.eef, {s.eef[0], s.eef[1], kWallTop + 0.12}, 15.0, &in);
        in.action[6] = -1;
        const Vec3 c = s.Obj(14);
        const bool placed = std::abs(obj[0] - c[0]) < 0.5 * kBinHalfX - 0.005 &&
                            std::abs(obj[1] - c[1]) < 0.5 * kBinHalfY - 0.005 && obj[2] < kFloorTop + kInBinHeight;
        if (!placed && timer_ > 5) Enter(kApproach);
        break;
      }
    }
    last_opening_ = s.opening;
    last_z_ = s.eef[2];
    return in;
  }

 private:
  void Enter(Phase p) { phase_ = p, timer_ = 0, stall_ = 0; }
  // a slow operator lines up with a firmer hand: the xy gain of precise moves
  double AlignGain() const { return std::min(25.0, 12.0 / traits().speed); }

  ObjectSpec spec_;
  Phase phase_ = kApproach;
  int timer_ = 0;
  int stall_ = 0;  // descent steps without progress
  double last_opening_ = 1, last_z_ = 0;
  Vec3 held_{0, 0, 0};  // object centre minus tcp when the grasp closed
  Vec3 place_offset_{0, 0, 0};
  double carry_clearance_ = 0.05;  // object bottom over the wall tops while carrying
  double release_height_ = 0.005;  // object bottom over the bin floor when the gripper opens
};

}  // namespace

TaskEntry PickPlaceBreadEntry() {
  return {"PickPlaceBread", "move the bread from the right bin into its quadrant of the left bin",
          [] { return std::unique_ptr<Task>(new PickPlaceTask(kBread)); },
          [] { return std::unique_ptr<Expert>(new PickPlaceExpert(kBread)); }};
}

TaskEntry PickPlaceCanEntry() {
  return {"PickPlaceCan", "move the can from the right bin into its quadrant of the left bin",
          [] { return std::unique_ptr<Task>(new PickPlaceTask(kCan)); },
          [] { return std::unique_ptr<Expert>(new PickPlaceExpert(kCan)); }};
}

TaskEntry PickPlaceMilkEntry() {
  return {"PickPlaceMilk", "move the milk carton from the right bin into its quadrant of the left bin",
          [] { return std::unique_ptr<Task>(new PickPlaceTask(kMilk)); },
          [] { return std::unique_ptr<Expert>(new PickPlaceExpert(kMilk)); }};
}

TaskEntry PickPlaceCerealEntry() {
  return {"PickPlaceCereal", "move the cereal box from the right bin into its quadrant of the left bin",
          [] { return std::unique_ptr<Task>(new PickPlaceTask(kCereal)); },
          [] { return std::unique_ptr<Expert>(new PickPlaceExpert(kCereal)); }};
}

}  // namespace plex::envs::panda
