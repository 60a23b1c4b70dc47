// Tasks: bin-picking, hand-insert, box-close, pick-place, pick-place-wall, pick-out-of-hole,
// shelf-place. All are grasp-and-carry tasks: they share the block, a table with a pit and one
// parametrised expert (CarryExpert).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "envs/sawyer/tasks.h"

namespace plex::envs::sawyer {
namespace {

// ---- shared scene helpers ------------------------------------------------------------------

// The suite's table top: x [-0.7, 0.7], y [0.2, 1.1], z [-0.06, 0].
constexpr double kTableX = 0.7, kTableY0 = 0.2, kTableY1 = 1.1, kTableZ0 = -0.06;
constexpr double kBlockHalf = 0.02;  // graspable blocks are 0.04 m cubes

// A graspable 0.04 m cube (free joint and body share `name`); its centre is object 1.
std::string BlockXml(const std::string& name, const Vec3& pos, const char* rgba) {
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "    <body name=\"%s\" pos=\"%.3f %.3f %.3f\">\n      <freejoint name=\"%s\"/>\n"
                "      <geom type=\"box\" size=\"%.3f %.3f %.3f\" rgba=\"%s\" density=\"1000\" "
                "friction=\"1.5 0.01 0.001\" condim=\"4\"/>\n    </body>\n",
                name.c_str(), pos[0], pos[1], pos[2], name.c_str(), kBlockHalf, kBlockHalf, kBlockHalf, rgba);
  return buf;
}

// A box geom in a body frame given by its corners (lo, hi); for MJCF text.
std::string BoxGeom(const std::string& name, const Vec3& lo, const Vec3& hi, const char* rgba) {
  char buf[384];
  std::snprintf(
      buf, sizeof(buf), "      <geom%s%s%s type=\"box\" pos=\"%.4f %.4f %.4f\" size=\"%.4f %.4f %.4f\" rgba=\"%s\"/>\n",
      name.empty() ? "" : " name=\"", name.c_str(), name.empty() ? "" : "\"", (lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2,
      (lo[2] + hi[2]) / 2, (hi[0] - lo[0]) / 2, (hi[1] - lo[1]) / 2, (hi[2] - lo[2]) / 2, rgba);
  return buf;
}

// Reshapes a world-body box geom at reset to span the corners lo..hi (the bounding radius
// feeds the collision broad phase, so it follows the size).
void SetWorldBox(Scene& s, int geom, const Vec3& lo, const Vec3& hi) {
  mjModel* m = s.model();
  double r2 = 0;
  for (int i = 0; i < 3; ++i) {
    m->geom_pos[3 * geom + i] = (lo[i] + hi[i]) / 2;
    m->geom_size[3 * geom + i] = (hi[i] - lo[i]) / 2;
    r2 += m->geom_size[3 * geom + i] * m->geom_size[3 * geom + i];
  }
  m->geom_rbound[geom] = std::sqrt(r2);
}

// A table top with a rectangular pit, standing in for the suite's table (hidden and made
// collision-free in Bind): four slabs around the opening and a floor slab at the pit's depth,
// reshaped at reset so the pit can move per episode.
class PitTable {
 public:
  explicit PitTable(std::string prefix) : prefix_(std::move(prefix)) {}

  std::string Xml() const {
    std::string xml;
    for (int i = 0; i < 4; ++i)  // placeholder shapes; Place() sets the real ones
      xml += BoxGeom(prefix_ + "_top" + std::to_string(i), {-0.1, 0.3, -0.06}, {0.1, 0.4, 0}, "0.72 0.6 0.45 1");
    xml += BoxGeom(prefix_ + "_pit", {-0.1, 0.3, -0.06}, {0.1, 0.4, -0.04}, "0.25 0.2 0.15 1");
    return xml;
  }
  void Bind(Scene& s) {
    mjModel* m = s.model();
    const int t = s.Geom("table");
    m->geom_group[t] = 3;  // not drawn
    m->geom_contype[t] = m->geom_conaffinity[t] = 0;
    for (int i = 0; i < 4; ++i) top_[i] = s.Geom(prefix_ + "_top" + std::to_string(i));
    pit_ = s.Geom(prefix_ + "_pit");
  }
  // Pit centred at (cx, cy), half-sizes hx, hy, floor at z = -depth.
  void Place(Scene& s, double cx, double cy, double hx, double hy, double depth) {
    const double x0 = cx - hx, x1 = cx + hx, y0 = cy - hy, y1 = cy + hy;
    SetWorldBox(s, top_[0], {-kTableX, kTableY0, kTableZ0}, {kTableX, y0, 0});  // front
    SetWorldBox(s, top_[1], {-kTableX, y1, kTableZ0}, {kTableX, kTableY1, 0});  // back
    SetWorldBox(s, top_[2], {-kTableX, y0, kTableZ0}, {x0, y1, 0});             // left
    SetWorldBox(s, top_[3], {x1, y0, kTableZ0}, {kTableX, y1, 0});              // right
    SetWorldBox(s, pit_, {x0, y0, kTableZ0}, {x1, y1, -depth});
  }

 private:
  std::string prefix_;
  int top_[4] = {-1, -1, -1, -1};
  int pit_ = -1;
};

// Rejection-samples an object xy box and a goal box until they are `min_xy` apart.
void SampleApart(Rng& rng, const Vec3& obj_lo, const Vec3& obj_hi, const Vec3& goal_lo, const Vec3& goal_hi,
                 double min_xy, Vec3* obj, Vec3* goal) {
  do {
    for (int i = 0; i < 3; ++i) (*obj)[i] = rng.Uniform(obj_lo[i], obj_hi[i]);
    for (int i = 0; i < 3; ++i) (*goal)[i] = rng.Uniform(goal_lo[i], goal_hi[i]);
  } while (DistXY(*obj, *goal) < min_xy);
}

// Base for the tasks whose object 1 is one free body and whose goal is a fixed point per episode.
class FreeObjectTask : public Task {
 public:
  ObjectState Objects(const Scene& s) const override { return BodyObjects(s, body_); }
  Vec3 Goal(const Scene&) const override { return goal_; }

 protected:
  void BindObject(Scene& s, const std::string& name) {
    joint_ = s.Joint(name);
    body_ = s.Body(name);
  }
  void SetGoal(Scene& s, const Vec3& goal) {
    goal_ = goal;
    s.SetGoalMarker(goal);
  }
  double GoalDist(const Scene& s) const { return Dist(s.BodyPos(body_), goal_); }

  int joint_ = -1, body_ = -1;
  Vec3 goal_{0, 0.85, 0.2};
};

// ---- shared expert -------------------------------------------------------------------------

// Grasping starts with the hand within these of the grasp point; a held object may then slip
// in the fingers (noisy actions loosen the grip now and then) by up to the hold tolerances.
constexpr double kGraspXy = 0.02, kGraspZ = 0.01;
constexpr double kHoldXy = 0.03, kHoldZ = 0.03;
// finger opening: below kClosed the fingers are on the object (about 0.5 for the 0.04 m blocks
// and handle); below kEmpty they closed past where any object would be, i.e. missed it
constexpr double kClosed = 0.65, kEmpty = 0.1;
constexpr double kRiseXy = 0.25;  // the largest xy action while an object rises to its safe height

// How the expert carries the grasped object (object 1) to its target (goal + offset).
struct CarryPlan {
  double safe_z = -1;    // object height for moves across the table (< 0: straight line)
  Vec3 offset{0, 0, 0};  // object-1 target relative to the goal
  bool release = false;  // placing tasks: open at the target and withdraw upward
  // the hand closes this far above (< 0: below) object 1's position; a block is best held with
  // the pads (tcp - 0.005 .. tcp + 0.045) over its whole height
  double grasp_dz = -0.01;
  // gain of delta = p * (target - current). Meta-World's 10-25 work without noise; 50 keeps
  // the hand within the grasp tolerances far more often under the data's action noise
  double p = 50;
};

// Stateless pick-and-carry expert, Meta-World style: every phase is read off the observation,
// so it recovers from a dropped object or a noisy step. Besides the current frame it reads the
// previous frame's finger opening: a lift starts only once the fingers have stopped closing
// (lifting a lid by a half-closed grip tilts it out of the fingers).
class CarryExpert : public Expert {
 public:
  explicit CarryExpert(const CarryPlan& plan) : plan_(plan) {}
  std::vector<double> Act(const Observation& obs) override;

 private:
  CarryPlan plan_;
};

std::vector<double> CarryExpert::Act(const Observation& obs) {
  const CarryPlan& plan = plan_;
  const StateView o(obs.state);
  const Vec3& hand = o.hand;
  const double prev_opening = obs.state[21];  // the previous frame starts at 18
  const Vec3 target = Add(o.goal, plan.offset);
  const Vec3 grasp = Add(o.pos1, {0, 0, plan.grasp_dz});
  const double hand_dxy = DistXY(hand, o.pos1), hand_dz = std::abs(hand[2] - o.pos1[2]);
  const bool at_grasp = hand_dxy < kGraspXy && std::abs(hand[2] - grasp[2]) < kGraspZ;
  const bool settled = prev_opening - o.opening < 0.02;
  const bool empty = o.opening < kEmpty;
  const bool holding = !empty && o.opening < kClosed && hand_dxy < kHoldXy && hand_dz < kHoldZ;
  if (plan.release && DistXY(o.pos1, target) < 0.02 && std::abs(o.pos1[2] - target[2]) < 0.015) {
    if (o.opening < 0.9 && holding) return MoveTo(hand, hand, plan.p, -1.0);  // let go in place
    return MoveTo(hand, {hand[0], hand[1], target[2] + 0.15}, plan.p, -1.0);  // withdraw
  }
  if (holding && settled) {
    // drive the object (not the hand) so a grasp offset does not matter; across the table the
    // object first rises to safe_z and travels at that height, then descends onto the target
    if (plan.safe_z < 0 || DistXY(o.pos1, target) < 0.02) return MoveTo(o.pos1, target, plan.p, 1.0);
    std::vector<double> a = MoveTo(o.pos1, {target[0], target[1], std::max(plan.safe_z, target[2])}, plan.p, 1.0);
    if (o.pos1[2] < plan.safe_z - 0.02) {
      // rising: creep towards the target at a quarter speed, which stays clear of the obstacle
      // (it is farther than a quarter of the rise) and stops noise walking the object off
      const double n = std::hypot(a[0], a[1]);
      if (n > kRiseXy) a[0] *= kRiseXy / n, a[1] *= kRiseXy / n;
    }
    return a;
  }
  // close while following the grasp point, which keeps the fingers centred under noise
  if (!empty && (at_grasp || holding)) return MoveTo(hand, grasp, plan.p, 1.0);
  if (hand_dxy > kGraspXy) return MoveTo(hand, Add(o.pos1, {0, 0, 0.1}), plan.p, -1.0);  // above
  return MoveTo(hand, grasp, plan.p, -1.0);  // descend (or reopen after a miss)
}

template <const CarryPlan& kPlan>
std::unique_ptr<Expert> MakeCarryExpert() {
  return std::unique_ptr<Expert>(new CarryExpert(kPlan));
}

// ---- pick-place ----------------------------------------------------------------------------

// pick-place: grasp a block and carry it to a goal point in the air.
class PickPlace : public FreeObjectTask {
 public:
  std::string WorldXml() const override { return BlockXml("pickplace_obj", {0, 0.6, 0.02}, "0.9 0.5 0.1 1"); }
  void Bind(Scene& s) override { BindObject(s, "pickplace_obj"); }
  void Reset(Scene& s, Rng& rng) override {
    Vec3 obj, goal;
    SampleApart(rng, {-0.1, 0.6, 0.02}, {0.1, 0.7, 0.02}, {-0.1, 0.8, 0.05}, {0.1, 0.9, 0.3}, 0.15, &obj, &goal);
    s.SetFreePose(joint_, obj);
    SetGoal(s, goal);
  }
  bool Success(const Scene& s) const override { return GoalDist(s) < 0.07; }
};

constexpr CarryPlan kPickPlacePlan{};

// ---- pick-place-wall -----------------------------------------------------------------------

// pick-place-wall: as pick-place, but a wall stands between the block and the goal.
constexpr double kWallY = 0.75, kWallTop = 0.12;

class PickPlaceWall : public FreeObjectTask {
 public:
  std::string WorldXml() const override {
    return BlockXml("ppwall_obj", {0, 0.6, 0.02}, "0.9 0.5 0.1 1") + "    <body name=\"ppwall_wall\">\n" +
           BoxGeom("ppwall_wall", {-0.25, kWallY - 0.01, 0}, {0.25, kWallY + 0.01, kWallTop}, "0.35 0.55 0.75 1") +
           "    </body>\n";
  }
  void Bind(Scene& s) override { BindObject(s, "ppwall_obj"); }
  void Reset(Scene& s, Rng& rng) override {
    Vec3 obj, goal;
    SampleApart(rng, {-0.05, 0.6, 0.02}, {0.05, 0.65, 0.02}, {-0.05, 0.85, 0.05}, {0.05, 0.9, 0.3}, 0.15, &obj, &goal);
    s.SetFreePose(joint_, obj);
    SetGoal(s, goal);
  }
  bool Success(const Scene& s) const override { return GoalDist(s) < 0.07; }
};

// the block's bottom clears the wall top by 5 cm
constexpr CarryPlan kPickPlaceWallPlan{kWallTop + kBlockHalf + 0.05};

// ---- bin-picking ---------------------------------------------------------------------------

// bin-picking: move a cube from the left bin into the right one. The two bins share their
// middle wall; the left bin is wider so the open fingers (0.053 m either side of the cube)
// fit beside a cube anywhere in its start box.
constexpr double kBinWall = 0.05;                       // wall height
constexpr double kBinFloor = 0.004;                     // floor plate thickness
constexpr double kBinX[4] = {-0.29, 0.03, 0.04, 0.21};  // outer-left, middle (2 faces), outer-right
constexpr double kBinY0 = 0.57, kBinY1 = 0.83;
const Vec3 kBinGoal{0.12, 0.70, kBinFloor + kBlockHalf};  // right bin centre, cube resting

class BinPicking : public FreeObjectTask {
 public:
  std::string WorldXml() const override {
    const char* wall = "0.3 0.45 0.7 1";
    const double t = 0.01;
    std::string xml = BlockXml("binpick_obj", {-0.12, 0.7, 0.03}, "0.2 0.75 0.3 1");
    xml += "    <body name=\"binpick_bins\">\n";
    xml += BoxGeom("binpick_floor_l", {kBinX[0], kBinY0, 0}, {kBinX[1], kBinY1, kBinFloor}, "0.8 0.8 0.75 1");
    xml += BoxGeom("binpick_floor_r", {kBinX[2], kBinY0, 0}, {kBinX[3], kBinY1, kBinFloor}, "0.95 0.85 0.4 1");
    xml += BoxGeom("", {kBinX[0] - t, kBinY0, 0}, {kBinX[0], kBinY1, kBinWall}, wall);
    xml += BoxGeom("", {kBinX[1], kBinY0, 0}, {kBinX[2], kBinY1, kBinWall}, wall);
    xml += BoxGeom("", {kBinX[3], kBinY0, 0}, {kBinX[3] + t, kBinY1, kBinWall}, wall);
    xml += BoxGeom("", {kBinX[0] - t, kBinY0 - t, 0}, {kBinX[3] + t, kBinY0, kBinWall}, wall);
    xml += BoxGeom("", {kBinX[0] - t, kBinY1, 0}, {kBinX[3] + t, kBinY1 + t, kBinWall}, wall);
    return xml + "    </body>\n";
  }
  void Bind(Scene& s) override { BindObject(s, "binpick_obj"); }
  void Reset(Scene& s, Rng& rng) override {
    s.SetFreePose(joint_, {rng.Uniform(-0.21, -0.03), rng.Uniform(0.65, 0.75), kBinFloor + kBlockHalf});
    SetGoal(s, kBinGoal);
  }
  bool Success(const Scene& s) const override { return GoalDist(s) < 0.05; }
};

// over the walls with 4 cm to spare, down onto the right bin's floor, let go
constexpr CarryPlan kBinPickingPlan{kBinWall + kBlockHalf + 0.04, {0, 0, 0}, true};

// ---- hand-insert ---------------------------------------------------------------------------

// hand-insert: carry a block into a square pit in the table; the goal is the block's centre
// resting on the pit floor, 0.02 below the table top.
constexpr double kInsertHalf = 0.06, kInsertDepth = 0.04;

class HandInsert : public FreeObjectTask {
 public:
  TaskInfo Info() const override {
    TaskInfo info;
    info.hand_low[2] = -0.05;  // the fingers reach into the pit
    return info;
  }
  std::string WorldXml() const override {
    return BlockXml("handins_obj", {0, 0.65, 0.02}, "0.85 0.25 0.6 1") + table_.Xml();
  }
  void Bind(Scene& s) override {
    BindObject(s, "handins_obj");
    table_.Bind(s);
  }
  void Reset(Scene& s, Rng& rng) override {
    Vec3 obj, goal;
    SampleApart(rng, {-0.1, 0.6, kBlockHalf}, {0.1, 0.7, kBlockHalf}, {-0.04, 0.8, 0}, {0.04, 0.88, 0}, 0.15, &obj,
                &goal);
    goal[2] = kBlockHalf - kInsertDepth;
    table_.Place(s, goal[0], goal[1], kInsertHalf, kInsertHalf, kInsertDepth);
    s.SetFreePose(joint_, obj);
    SetGoal(s, goal);
  }
  bool Success(const Scene& s) const override { return GoalDist(s) < 0.05; }

 private:
  PitTable table_{"handins"};
};

// just clear of the table top, then straight down into the pit
constexpr CarryPlan kHandInsertPlan{kBlockHalf + 0.04, {0, 0, 0}, true};

// ---- pick-out-of-hole ----------------------------------------------------------------------

// pick-out-of-hole: the block starts in a pit (its top 1 cm above the table) and goes to a goal
// point in the air. The pit is wide along x so the open fingers fit in beside the block.
constexpr double kHoleDepth = 0.03;
const Vec3 kHoleCentre{0, 0.75, 0};

class PickOutOfHole : public FreeObjectTask {
 public:
  TaskInfo Info() const override {
    TaskInfo info;
    info.hand_low[2] = -0.05;
    return info;
  }
  std::string WorldXml() const override {
    return BlockXml("pickhole_obj", {0, 0.75, -0.01}, "0.2 0.6 0.85 1") + table_.Xml();
  }
  void Bind(Scene& s) override {
    BindObject(s, "pickhole_obj");
    table_.Bind(s);
  }
  void Reset(Scene& s, Rng& rng) override {
    table_.Place(s, kHoleCentre[0], kHoleCentre[1], 0.075, 0.04, kHoleDepth);
    s.SetFreePose(joint_, {kHoleCentre[0], kHoleCentre[1], kBlockHalf - kHoleDepth});
    SetGoal(s, {rng.Uniform(-0.1, 0.1), rng.Uniform(0.5, 0.6), rng.Uniform(0.15, 0.3)});
  }
  bool Success(const Scene& s) const override { return GoalDist(s) < 0.07; }

 private:
  PitTable table_{"pickhole"};
};

// straight up out of the pit first
constexpr CarryPlan kPickOutOfHolePlan{kBlockHalf + 0.04};

// ---- shelf-place ---------------------------------------------------------------------------

// shelf-place: put a block on a shelf board at the back. The shelf (a board on four thin legs
// with a low lip at the back; side and back panels would hide the table from the corner camera)
// moves with the goal, the block's centre resting on the board.
constexpr double kShelfTop = 0.28, kShelfHalfX = 0.15, kShelfHalfY = 0.07;

class ShelfPlace : public FreeObjectTask {
 public:
  std::string WorldXml() const override {
    const char* wood = "0.45 0.3 0.2 1";
    const double bx = kShelfHalfX, by = kShelfHalfY, leg = 0.012, top = kShelfTop;
    std::string xml = BlockXml("shelf_obj", {0, 0.55, 0.02}, "0.9 0.8 0.1 1");
    xml += "    <body name=\"shelf_frame\" pos=\"0 0.85 0\">\n";
    xml += BoxGeom("", {-bx, -by, top - 0.02}, {bx, by, top}, wood);
    xml += BoxGeom("", {-bx, by - 0.01, top}, {bx, by, top + 0.03}, wood);
    for (double sx : {-1.0, 1.0})
      for (double sy : {-1.0, 1.0}) {
        const double x = sx * (bx - leg), y = sy * (by - leg);
        xml += BoxGeom("", {x - leg, y - leg, 0}, {x + leg, y + leg, top - 0.02}, wood);
      }
    return xml + "    </body>\n";
  }
  void Bind(Scene& s) override {
    BindObject(s, "shelf_obj");
    frame_ = s.Body("shelf_frame");
  }
  void Reset(Scene& s, Rng& rng) override {
    Vec3 obj, goal;
    SampleApart(rng, {-0.1, 0.5, kBlockHalf}, {0.1, 0.6, kBlockHalf}, {-0.1, 0.8, 0}, {0.1, 0.9, 0}, 0.15, &obj, &goal);
    s.SetBodyPos(frame_, goal);
    goal[2] = kShelfTop + kBlockHalf;
    s.SetFreePose(joint_, obj);
    SetGoal(s, goal);
  }
  bool Success(const Scene& s) const override { return GoalDist(s) < 0.07; }

 private:
  int frame_ = -1;
};

// up above the board first, across, then down onto it
constexpr CarryPlan kShelfPlacePlan{kShelfTop + kBlockHalf + 0.04, {0, 0, 0}, true};

// ---- box-close -----------------------------------------------------------------------------

// box-close: lift a lid by its handle and put it on an open box. Object 1 is the handle (the
// grasp point) with the lid's orientation; the goal is the centre of the box's rim.
constexpr double kBoxHalf = 0.06, kBoxHeight = 0.08;
constexpr double kLidHalf = 0.065, kLidThick = 0.008;  // half sizes
constexpr double kHandleHalf[3] = {0.02, 0.03, 0.02};
constexpr double kHandleAbove = kLidThick + kHandleHalf[2];  // handle centre above the plate centre

class BoxClose : public Task {
 public:
  std::string WorldXml() const override {
    char lid[1024];
    std::snprintf(lid, sizeof(lid),
                  "    <body name=\"boxclose_lid\" pos=\"0 0.52 %.3f\">\n      <freejoint name=\"boxclose_lid\"/>\n"
                  "      <geom type=\"box\" size=\"%.3f %.3f %.3f\" rgba=\"0.9 0.6 0.2 1\" density=\"200\"/>\n"
                  "      <geom name=\"boxclose_handle\" type=\"box\" pos=\"0 0 %.3f\" size=\"%.3f %.3f %.3f\" "
                  "rgba=\"0.3 0.2 0.15 1\" density=\"500\" friction=\"1.5 0.01 0.001\" condim=\"4\"/>\n    </body>\n",
                  kLidThick, kLidHalf, kLidHalf, kLidThick, kHandleAbove, kHandleHalf[0], kHandleHalf[1],
                  kHandleHalf[2]);
    const char* blue = "0.25 0.45 0.8 1";
    const double b = kBoxHalf, t = 0.01, h = kBoxHeight;
    std::string xml = lid;
    xml += "    <body name=\"boxclose_box\" pos=\"0 0.75 0\">\n";
    xml += BoxGeom("", {-b, -b, 0}, {-b + t, b, h}, blue);
    xml += BoxGeom("", {b - t, -b, 0}, {b, b, h}, blue);
    xml += BoxGeom("", {-b + t, -b, 0}, {b - t, -b + t, h}, blue);
    xml += BoxGeom("", {-b + t, b - t, 0}, {b - t, b, h}, blue);
    return xml + "    </body>\n";
  }
  void Bind(Scene& s) override {
    lid_joint_ = s.Joint("boxclose_lid");
    lid_ = s.Body("boxclose_lid");
    handle_ = s.Geom("boxclose_handle");
    box_ = s.Body("boxclose_box");
  }
  void Reset(Scene& s, Rng& rng) override {
    Vec3 lid, box;
    SampleApart(rng, {-0.05, 0.5, kLidThick}, {0.05, 0.55, kLidThick}, {-0.1, 0.7, 0}, {0.1, 0.8, 0}, 0.25, &lid, &box);
    s.SetFreePose(lid_joint_, lid);
    s.SetBodyPos(box_, box);
    goal_ = {box[0], box[1], kBoxHeight};
    s.SetGoalMarker(goal_);
  }
  ObjectState Objects(const Scene& s) const override {
    ObjectState o;
    o.pos1 = s.GeomPos(handle_);
    o.quat1 = s.BodyQuat(lid_);
    return o;
  }
  Vec3 Goal(const Scene&) const override { return goal_; }
  bool Success(const Scene& s) const override { return Dist(s.BodyPos(lid_), goal_) < 0.08; }

 private:
  int lid_joint_ = -1, lid_ = -1, handle_ = -1, box_ = -1;
  Vec3 goal_{0, 0.75, kBoxHeight};
};

// the handle's target is where it sits with the lid on the rim; the plate clears the rim by 4 cm
// (lid plate bottom = handle - kHandleAbove - kLidThick); the pads close at the handle's centre
constexpr CarryPlan kBoxClosePlan{
    kBoxHeight + kHandleAbove + kLidThick + 0.04, {0, 0, kLidThick + kHandleAbove}, true, 0.0};

template <class T>
std::unique_ptr<Task> Make() {
  return std::unique_ptr<Task>(new T);
}

}  // namespace

void AddPickPlaceTasks(std::vector<TaskEntry>* out) {
  out->push_back({"bin-picking", "move a cube from the left bin into the right bin", Make<BinPicking>,
                  MakeCarryExpert<kBinPickingPlan>});
  out->push_back({"hand-insert", "carry a block into a square hole in the table", Make<HandInsert>,
                  MakeCarryExpert<kHandInsertPlan>});
  out->push_back({"box-close", "lift a lid by its handle and put it on an open box", Make<BoxClose>,
                  MakeCarryExpert<kBoxClosePlan>});
  out->push_back({"pick-place", "grasp a block and carry it to a goal point in the air", Make<PickPlace>,
                  MakeCarryExpert<kPickPlacePlan>});
  out->push_back({"pick-place-wall", "lift a block over a wall to a goal point behind it", Make<PickPlaceWall>,
                  MakeCarryExpert<kPickPlaceWallPlan>});
  out->push_back({"pick-out-of-hole", "lift a block out of a hole in the table to a goal point in the air",
                  Make<PickOutOfHole>, MakeCarryExpert<kPickOutOfHolePlan>});
  out->push_back({"shelf-place", "put a block on a shelf board at the back of the table", Make<ShelfPlace>,
                  MakeCarryExpert<kShelfPlacePlan>});
}

}  // namespace plex::envs::sawyer
