// Reaching and pushing tasks: reach, reach-wall, push, push-wall, push-back, soccer, sweep,
// sweep-into.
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

// A reset box. A flat coordinate (lo == hi) draws nothing, so adding a fixed height to a box
// does not shift the generator's stream.
struct Box {
  Vec3 lo, hi;
  Vec3 Sample(Rng& rng) const {
    Vec3 v;
    for (int i = 0; i < 3; ++i) v[i] = lo[i] == hi[i] ? lo[i] : rng.Uniform(lo[i], hi[i]);
    return v;
  }
};

// Heights of the hand's tcp (the point between the fingertips) for work on the table top.
constexpr double kHandLowZ = 0.007;  // the pads' bottom (tcp - 0.005) stays just above the table
constexpr double kGraspZ = 0.01;     // pads low on a 4 cm object (a high grip tips it), palm above it
// carrying lifts the object 1 cm: pinched between two pads it would pivot about the pinch axis
// if its bottom dragged on the table
constexpr double kCarryZ = kGraspZ + 0.01;
constexpr double kAboveZ = 0.1;  // approach height, clear of every object in the family

// Objects of the family (metres).
constexpr double kPuckRadius = 0.02, kPuckHalfHeight = 0.02;
constexpr double kCubeHalf = 0.02;
constexpr double kBallRadius = 0.026;

// Contact parameters for grasped objects: the default soft contact lets the 25 N pads sink
// millimetres into a light object, which then pivots out of the grip.
constexpr char kStiffContact[] = "solref=\"0.005 1\" solimp=\"0.99 0.999 0.001\" solmix=\"10\"";

TaskInfo LowHandInfo() {
  TaskInfo info;
  info.hand_low[2] = kHandLowZ;
  return info;
}

// Hides the suite's table from the renderer and from contacts, for tasks that build their own
// table top (with an edge or a hole).
void HideBaseTable(Scene& s) {
  mjModel* m = s.model();
  const int table = s.Geom("table");
  m->geom_group[table] = 3;
  m->geom_contype[table] = m->geom_conaffinity[table] = 0;
}

// A piece of table top (z -0.06..0) over [x0, x1] x [y0, y1]; `extra` adds attributes, e.g. to
// make it drawn only or colliding only.
std::string TableBox(const std::string& name, double x0, double x1, double y0, double y1, const char* extra = "") {
  return Fmt(
      "      <geom name=\"%s\" type=\"box\" pos=\"%.4f %.4f -0.03\" size=\"%.4f %.4f 0.03\" "
      "rgba=\"0.72 0.6 0.45 1\" %s/>\n",
      name.c_str(), (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2, (y1 - y0) / 2, extra);
}

// ---------------------------------------------------------------------------------------------
// Expert building blocks (stateless functions of the state, Meta-World style)

// Meta-World's pick phases: above the object, down with the gripper open, close, then drag it
// just above the table so that it heads for `dest` (xy). A missed grasp re-approaches from above.
std::vector<double> GraspAndDrag(const StateView& o, const Vec3& dest) {
  constexpr double kPlace = 25;  // stiff: under action noise p 10 misses the 2 cm tolerances
  const Vec3& h = o.hand;
  const Vec3& obj = o.pos1;
  const double xy = DistXY(h, obj);
  const bool low = h[2] < kCarryZ + 0.01;
  // the pads rest on a 4 cm object at an opening of about 0.5; near 0 they closed on nothing
  const bool closed_on_it = o.opening < 0.62 && o.opening > 0.25;
  if (low && xy < 0.03 && closed_on_it) return MoveTo(h, {dest[0], dest[1], kCarryZ}, kPlace, 1);
  if (low && o.opening <= 0.25) return MoveTo(h, {obj[0], obj[1], kAboveZ}, kPlace, -1);
  // open pads pass either side of an object within 1.5 cm in x, so the hand may re-centre low
  const bool straddling = o.opening > 0.8 && std::abs(h[0] - obj[0]) < 0.015 && std::abs(h[1] - obj[1]) < 0.05;
  if (xy > 0.02 && !straddling) {
    // lift before moving across so the fingers do not knock the object
    if (h[2] < kAboveZ - 0.03) return MoveTo(h, {h[0], h[1], kAboveZ}, kPlace, -1);
    return MoveTo(h, {obj[0], obj[1], kAboveZ}, kPlace, -1);
  }
  if (xy > 0.02 || h[2] > kGraspZ + 0.01) return MoveTo(h, {obj[0], obj[1], kGraspZ}, kPlace, -1);
  return MoveTo(h, {obj[0], obj[1], kGraspZ}, kPlace, 1);
}

// Pushing with the closed pads (one block, 0.032 x 0.024 m) at the height of a ball's centre.
constexpr double kPushZ = 0.01;
constexpr double kPadsHalfX = 0.016, kPadsHalfY = 0.012;
constexpr double kOverBallZ = 0.08;  // the pads' bottom clears the ball's top

// Where the hand stands relative to `obj` for a push along the unit table direction `dir`:
// distance behind the object along dir, and sideways offset.
struct PushFrame {
  double along, lateral;
};
PushFrame InPushFrame(const Vec3& h, const Vec3& obj, const Vec3& dir) {
  const double rx = h[0] - obj[0], ry = h[1] - obj[1];
  return {rx * dir[0] + ry * dir[1], -rx * dir[1] + ry * dir[0]};
}
bool InPushPosture(const Vec3& h, const Vec3& obj, const Vec3& dir, double standoff) {
  const PushFrame f = InPushFrame(h, obj, dir);
  return h[2] < kPushZ + 0.02 && std::abs(f.lateral) < 0.018 && f.along > -standoff - 0.03 &&
         f.along < -standoff + 0.01;
}

// MoveTo with a gain of its own along `dir` (slow contact: a ball shoved hard rolls away) and
// a stiff one across it and in z (stay in line under action noise).
std::vector<double> MoveAlong(const Vec3& h, const Vec3& target, const Vec3& dir, double p_along, double grip) {
  constexpr double kStiff = 25;
  const Vec3 d = Sub(target, h);
  const double along = d[0] * dir[0] + d[1] * dir[1];
  std::vector<double> a = {p_along * along * dir[0] + kStiff * (d[0] - along * dir[0]),
                           p_along * along * dir[1] + kStiff * (d[1] - along * dir[1]), kStiff * d[2], grip};
  for (int i = 0; i < 3; ++i) a[i] = std::clamp(a[i], -1.0, 1.0);
  return a;
}

// Pushes `obj` along `dir` (an axis: the pads' faces are axis-aligned, so an axis push keeps
// the contact on one face and the object straight) by about `step` per control target.
// From behind the object the hand slides into place low; from anywhere else it goes over.
std::vector<double> PushAlong(const Vec3& h, const Vec3& obj, const Vec3& dir, double standoff, double step) {
  const Vec3 stand = {obj[0] - dir[0] * standoff, obj[1] - dir[1] * standoff, kPushZ};
  if (InPushPosture(h, obj, dir, standoff))
    return MoveAlong(h, {obj[0] + dir[0] * step, obj[1] + dir[1] * step, kPushZ}, dir, 5, 1);
  const PushFrame f = InPushFrame(h, obj, dir);
  const bool low = h[2] < kPushZ + 0.02;
  if (low && std::abs(f.lateral) < 0.08 && f.along < -standoff) return MoveAlong(h, stand, dir, 10, 1);
  // come down 2 cm further back than the stand-off point, so that an xy error on the way down
  // does not land the pads on the object
  const Vec3 drop = {stand[0] - dir[0] * 0.02, stand[1] - dir[1] * 0.02, kPushZ};
  if (DistXY(h, drop) > 0.02) {
    if (h[2] < kOverBallZ - 0.01 && DistXY(h, obj) < 0.1) return MoveTo(h, {h[0], h[1], kOverBallZ}, 25, 1);
    return MoveTo(h, {drop[0], drop[1], kOverBallZ}, 25, 1);
  }
  return MoveTo(h, drop, 25, 1);
}

// ---------------------------------------------------------------------------------------------
// reach, reach-wall, push, push-wall, push-back: a puck (object 1) and a goal, optionally with
// a short wall between them.

struct Wall {
  double x, y;  // centre on the table
  double half_len, half_thick, height;
};
// reach-wall: tall enough that the straight path to a low goal hits it; the hand goes over
constexpr Wall kReachWall{0.06, 0.75, 0.12, 0.01, 0.2};
// push-wall: the puck must go round its left end
constexpr Wall kPushWall{0.1, 0.75, 0.12, 0.01, 0.12};

struct PuckSpec {
  Box puck, goal;
  double threshold;
  bool hand_at_goal;  // reach: success is the hand (not the puck) at the goal
  const Wall* wall;   // nullptr: no wall
};

class PuckTask : public Task {
 public:
  explicit PuckTask(const PuckSpec& spec) : spec_(spec) {}
  TaskInfo Info() const override { return spec_.hand_at_goal ? TaskInfo{} : LowHandInfo(); }
  std::string WorldXml() const override {
    std::string xml =
        Fmt("    <body name=\"puck\" pos=\"0 0.6 %.3f\">\n"
            "      <joint name=\"puck\" type=\"free\" damping=\"0.002\"/>\n"
            "      <geom type=\"cylinder\" size=\"%.3f %.3f\" rgba=\"0.2 0.4 0.8 1\" density=\"500\" %s/>\n"
            "    </body>\n",
            kPuckHalfHeight, kPuckRadius, kPuckHalfHeight, kStiffContact);
    if (spec_.wall) {
      const Wall& w = *spec_.wall;
      xml +=
          Fmt("    <geom name=\"puck_wall\" type=\"box\" pos=\"%.3f %.3f %.3f\" size=\"%.3f %.3f %.3f\" "
              "rgba=\"0.45 0.5 0.55 1\"/>\n",
              w.x, w.y, w.height / 2, w.half_len, w.half_thick, w.height / 2);
    }
    return xml;
  }
  void Bind(Scene& s) override {
    puck_ = s.Joint("puck");
    puck_body_ = s.Body("puck");
  }
  void Reset(Scene& s, Rng& rng) override {
    // object and goal at least 0.15 m apart, as Meta-World rejects closer samples
    Vec3 obj;
    do {
      obj = spec_.puck.Sample(rng);
      goal_ = spec_.goal.Sample(rng);
    } while (DistXY(obj, goal_) < 0.15);
    s.SetFreePose(puck_, obj);
    s.SetGoalMarker(goal_);
  }
  ObjectState Objects(const Scene& s) const override { return BodyObjects(s, puck_body_); }
  Vec3 Goal(const Scene&) const override { return goal_; }
  bool Success(const Scene& s) const override {
    return Dist(spec_.hand_at_goal ? s.Hand() : s.BodyPos(puck_body_), goal_) < spec_.threshold;
  }

 private:
  PuckSpec spec_;
  int puck_ = -1, puck_body_ = -1;
  Vec3 goal_{0, 0.85, 0.2};
};

const PuckSpec kReachSpec{
    {{-0.1, 0.6, 0.02}, {0.1, 0.7, 0.02}}, {{-0.1, 0.8, 0.05}, {0.1, 0.9, 0.3}}, 0.05, true, nullptr};
const PuckSpec kReachWallSpec{
    {{-0.05, 0.6, 0.02}, {0.05, 0.65, 0.02}}, {{-0.05, 0.85, 0.05}, {0.05, 0.9, 0.3}}, 0.05, true, &kReachWall};
const PuckSpec kPushSpec{
    {{-0.1, 0.6, 0.02}, {0.1, 0.7, 0.02}}, {{-0.1, 0.8, 0.02}, {0.1, 0.9, 0.02}}, 0.05, false, nullptr};
const PuckSpec kPushWallSpec{
    {{-0.05, 0.6, 0.02}, {0.05, 0.65, 0.02}}, {{-0.05, 0.85, 0.02}, {0.05, 0.9, 0.02}}, 0.07, false, &kPushWall};
const PuckSpec kPushBackSpec{
    {{-0.1, 0.8, 0.02}, {0.1, 0.85, 0.02}}, {{-0.1, 0.6, 0.02}, {0.1, 0.7, 0.02}}, 0.07, false, nullptr};

std::vector<double> ReachExpert(const StateView& o) { return MoveTo(o.hand, o.goal, 5.0, 0.0); }

// Over the wall at a safe height, then down to the goal; a hand low in front of the wall
// first rises (backing off if it is against the wall).
std::vector<double> ReachWallExpert(const StateView& o) {
  const Vec3& h = o.hand;
  const Wall& w = kReachWall;
  const double safe_z = w.height + 0.05;
  if (h[1] < w.y + w.half_thick + 0.035) {
    if (h[2] < safe_z - 0.015) return MoveTo(h, {o.goal[0], std::min(h[1], w.y - 0.06), safe_z}, 10, 0);
    return MoveTo(h, {o.goal[0], o.goal[1], safe_z}, 10, 0);
  }
  return MoveTo(h, o.goal, 10, 0);
}

std::vector<double> PushExpert(const StateView& o) { return GraspAndDrag(o, o.goal); }

// Drags the puck sideways to clear the wall's left end (the palm is 0.11 m wide), past the
// wall, then to the goal. The "clear" test has 2 cm of slack over the waypoint so that noise
// around the waypoint does not send the puck back.
std::vector<double> PushWallExpert(const StateView& o) {
  const Vec3& p = o.pos1;
  const Wall& w = kPushWall;
  const double x_clear = w.x - w.half_len - 0.095;
  if (p[1] > w.y + 0.06) return GraspAndDrag(o, o.goal);
  if (p[0] < x_clear + 0.02) return GraspAndDrag(o, {x_clear, w.y + 0.08, 0});
  return GraspAndDrag(o, {x_clear, std::min(p[1], w.y - 0.07), 0});
}

// ---------------------------------------------------------------------------------------------
// soccer: push a ball into a goal frame (back wall and two low sides, open towards the robot).

constexpr double kNetHalfWidth = 0.07;  // inside, between the side walls

class Soccer : public Task {
 public:
  TaskInfo Info() const override { return LowHandInfo(); }
  std::string WorldXml() const override {
    // rolling is damped (grass) so a pushed ball stops within a few centimetres
    std::string xml =
        Fmt("    <body name=\"soccer_ball\" pos=\"0 0.65 %.3f\">\n"
            "      <joint name=\"soccer_ball\" type=\"free\" damping=\"0.02\"/>\n"
            "      <geom type=\"sphere\" size=\"%.3f\" density=\"300\" rgba=\"0.95 0.85 0.15 1\"/>\n"
            "    </body>\n"
            "    <body name=\"soccer_net\" pos=\"0 0.85 0\">\n",
            kBallRadius, kBallRadius);
    const double side_x = kNetHalfWidth + 0.005;
    // a tall back wall stops the ball; low sides let the palm pass over them
    xml += Fmt("      <geom type=\"box\" pos=\"0 0.055 0.04\" size=\"%.3f 0.005 0.04\" rgba=\"0.95 0.95 0.95 1\"/>\n",
               side_x + 0.005);
    for (double sx : {-side_x, side_x})
      xml +=
          Fmt("      <geom type=\"box\" pos=\"%.3f 0.005 0.0225\" size=\"0.005 0.05 0.0225\" "
              "rgba=\"0.95 0.95 0.95 1\"/>\n",
              sx);
    xml += "    </body>\n";
    return xml;
  }
  void Bind(Scene& s) override {
    ball_ = s.Joint("soccer_ball");
    ball_body_ = s.Body("soccer_ball");
    net_ = s.Body("soccer_net");
  }
  void Reset(Scene& s, Rng& rng) override {
    const Box ball_box{{-0.1, 0.6, kBallRadius}, {0.1, 0.7, kBallRadius}};
    const Box goal_box{{-0.1, 0.8, kBallRadius}, {0.1, 0.88, kBallRadius}};
    Vec3 ball;
    do {
      ball = ball_box.Sample(rng);
      goal_ = goal_box.Sample(rng);
    } while (DistXY(ball, goal_) < 0.15);
    s.SetFreePose(ball_, ball);
    s.SetBodyPos(net_, {goal_[0], goal_[1], 0});
    s.SetGoalMarker(goal_);
  }
  ObjectState Objects(const Scene& s) const override { return BodyObjects(s, ball_body_); }
  Vec3 Goal(const Scene&) const override { return goal_; }
  bool Success(const Scene& s) const override { return Dist(s.BodyPos(ball_body_), goal_) < 0.07; }

 private:
  int ball_ = -1, ball_body_ = -1, net_ = -1;
  Vec3 goal_{0, 0.85, kBallRadius};
};

// Two straight pushes: along x until the ball is in line with the goal, then along +y into the
// net (kept while the ball stays roughly in line).
std::vector<double> SoccerExpert(const StateView& o) {
  constexpr double kStandX = kBallRadius + kPadsHalfX + 0.004;
  constexpr double kStandY = kBallRadius + kPadsHalfY + 0.004;
  const Vec3& b = o.pos1;
  const double ex = o.goal[0] - b[0];
  const Vec3 plus_y{0, 1, 0};
  if (std::abs(ex) < 0.025 || (std::abs(ex) < 0.05 && InPushPosture(o.hand, b, plus_y, kStandY)))
    return PushAlong(o.hand, b, plus_y, kStandY, 0.03);
  return PushAlong(o.hand, b, {ex > 0 ? 1.0 : -1.0, 0, 0}, kStandX, std::min(0.03, std::abs(ex)));
}

// ---------------------------------------------------------------------------------------------
// sweep: drag a cube off the table's right edge; sweep-into: drag a cube into a square hole.

constexpr double kSweepEdgeX = 0.3;
constexpr double kHoleHalf = 0.04;     // the hole is 8 cm square (the cube 4 cm)
constexpr double kHoleFloorZ = -0.06;  // the cube rests with its top 2 cm below the table top

std::string CubeXml(const std::string& name, const char* rgba) {
  return Fmt(
      "    <body name=\"%s\" pos=\"0 0.65 %.3f\">\n"
      "      <freejoint name=\"%s\"/>\n"
      "      <geom type=\"box\" size=\"%.3f %.3f %.3f\" density=\"500\" rgba=\"%s\" %s/>\n"
      "    </body>\n",
      name.c_str(), kCubeHalf, name.c_str(), kCubeHalf, kCubeHalf, kCubeHalf, rgba, kStiffContact);
}

// The shared shape of the two: a cube on a table of the task's own, and a goal.
class CubeTask : public Task {
 public:
  explicit CubeTask(std::string cube) : cube_name_(std::move(cube)) {}
  TaskInfo Info() const override { return LowHandInfo(); }
  void Bind(Scene& s) override {
    HideBaseTable(s);
    cube_ = s.Joint(cube_name_);
    cube_body_ = s.Body(cube_name_);
  }
  ObjectState Objects(const Scene& s) const override { return BodyObjects(s, cube_body_); }
  Vec3 Goal(const Scene&) const override { return goal_; }

 protected:
  Vec3 SampleCube(Rng& rng) const { return Box{{-0.1, 0.6, kCubeHalf}, {0.1, 0.7, kCubeHalf}}.Sample(rng); }

  std::string cube_name_;
  int cube_ = -1, cube_body_ = -1;
  Vec3 goal_{0, 0, 0};
};

class Sweep : public CubeTask {
 public:
  Sweep() : CubeTask("sweep_cube") {}
  std::string WorldXml() const override {
    return TableBox("sweep_table", -0.7, kSweepEdgeX, 0.2, 1.1) + CubeXml("sweep_cube", "0.2 0.7 0.3 1");
  }
  void Bind(Scene& s) override {
    CubeTask::Bind(s);
    // the suite's table leg (drawn only) must not stick out past the new edge
    mjModel* m = s.model();
    const int leg = s.Geom("table_leg");
    const double x0 = m->geom_pos[3 * leg] - m->geom_size[3 * leg], x1 = kSweepEdgeX - 0.05;
    m->geom_pos[3 * leg] = (x0 + x1) / 2;
    m->geom_size[3 * leg] = (x1 - x0) / 2;
  }
  void Reset(Scene& s, Rng& rng) override {
    s.SetFreePose(cube_, SampleCube(rng));
    // the goal marks the edge at a sampled y (Meta-World: goal x at the edge, y in [0.6, 0.7])
    goal_ = {kSweepEdgeX, rng.Uniform(0.6, 0.7), kCubeHalf};
    s.SetGoalMarker(goal_);
  }
  // the cube's near face has crossed the edge: it falls (or is falling) off the table
  bool Success(const Scene& s) const override { return s.BodyPos(cube_body_)[0] > kSweepEdgeX + kCubeHalf; }
};

class SweepInto : public CubeTask {
 public:
  SweepInto() : CubeTask("sweepinto_cube") {}
  std::string WorldXml() const override {
    // The table top around the hole, in one body placed at the hole; the boxes reach past the
    // suite's table so a shifted hole leaves no gap. Drawn and colliding pieces differ: the
    // light is per vertex, so drawn boxes whose corners do not line up shade as visible bands
    // (hence a 3 x 3 grid less the hole); a box resting across a seam between colliding boxes
    // gets kicked by the neighbour's edge (hence full-width front and back boxes, seams only
    // next to the hole).
    constexpr double h = kHoleHalf;
    constexpr char kDrawOnly[] = "contype=\"0\" conaffinity=\"0\"";
    constexpr char kCollideOnly[] = "group=\"3\"";
    const double xs[] = {-0.76, -h, h, 0.76}, ys[] = {-0.66, -h, h, 0.31};
    std::string xml = "    <body name=\"sweepinto_table\" pos=\"0 0.84 0\">\n";
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (i != 1 || j != 1)
          xml += TableBox(Fmt("sweepinto_top%d%d", i, j), xs[i], xs[i + 1], ys[j], ys[j + 1], kDrawOnly);
    xml += TableBox("sweepinto_front", xs[0], xs[3], ys[0], ys[1], kCollideOnly);
    xml += TableBox("sweepinto_left", xs[0], xs[1], ys[1], ys[2], kCollideOnly);
    xml += TableBox("sweepinto_right", xs[2], xs[3], ys[1], ys[2], kCollideOnly);
    xml += TableBox("sweepinto_back", xs[0], xs[3], ys[2], ys[3], kCollideOnly);
    xml +=
        Fmt("      <geom name=\"sweepinto_floor\" type=\"box\" pos=\"0 0 %.3f\" size=\"%.3f %.3f 0.01\" "
            "rgba=\"0.25 0.2 0.15 1\"/>\n",
            kHoleFloorZ - 0.01, h + 0.005, h + 0.005);
    xml += "    </body>\n";
    return xml + CubeXml("sweepinto_cube", "0.85 0.45 0.1 1");
  }
  void Bind(Scene& s) override {
    CubeTask::Bind(s);
    table_ = s.Body("sweepinto_table");
  }
  void Reset(Scene& s, Rng& rng) override {
    s.SetFreePose(cube_, SampleCube(rng));
    // Meta-World fixes the hole at (0, 0.84); we let it move a little
    const Vec3 hole = Box{{-0.05, 0.82, 0}, {0.05, 0.86, 0}}.Sample(rng);
    s.SetBodyPos(table_, hole);
    goal_ = {hole[0], hole[1], kHoleFloorZ + kCubeHalf};  // where the cube rests in the hole
    s.SetGoalMarker(goal_);
  }
  // a cube dragged over the hole at table height is 0.06 from the goal: it must drop in
  bool Success(const Scene& s) const override { return Dist(s.BodyPos(cube_body_), goal_) < 0.05; }

 private:
  int table_ = -1;
};

// Drags the cube past the edge, lets go and backs away upwards.
std::vector<double> SweepExpert(const StateView& o) {
  if (o.pos1[0] > o.goal[0] + 0.04) return MoveTo(o.hand, {o.hand[0], o.hand[1], kAboveZ}, 10, -1);
  return GraspAndDrag(o, {o.goal[0] + 0.07, o.goal[1], 0});
}

// Drags the cube over the hole and lets go; once it is in, backs away upwards.
std::vector<double> SweepIntoExpert(const StateView& o) {
  const Vec3& c = o.pos1;
  if (c[2] < -0.01) return MoveTo(o.hand, {o.hand[0], o.hand[1], kAboveZ}, 10, -1);
  if (DistXY(c, o.goal) < 0.012 && o.hand[2] < kCarryZ + 0.01)
    return MoveTo(o.hand, {o.goal[0], o.goal[1], kCarryZ}, 10, -1);
  return GraspAndDrag(o, o.goal);
}

template <const PuckSpec* kSpec>
std::unique_ptr<Task> MakePuckTask() {
  return std::make_unique<PuckTask>(*kSpec);
}
template <class T>
std::unique_ptr<Task> Make() {
  return std::make_unique<T>();
}
template <FunctionExpert::Fn kFn>
std::unique_ptr<Expert> MakeExpert() {
  return std::make_unique<FunctionExpert>(kFn);
}

}  // namespace

void AddPushTasks(std::vector<TaskEntry>* out) {
  out->push_back(
      {"reach", "move the hand to a goal point above the table", MakePuckTask<&kReachSpec>, MakeExpert<ReachExpert>});
  out->push_back({"reach-wall", "move the hand over a wall to a goal point behind it", MakePuckTask<&kReachWallSpec>,
                  MakeExpert<ReachWallExpert>});
  out->push_back({"push", "push a puck to a goal on the table", MakePuckTask<&kPushSpec>, MakeExpert<PushExpert>});
  out->push_back({"push-wall", "push a puck around a short wall to a goal behind it", MakePuckTask<&kPushWallSpec>,
                  MakeExpert<PushWallExpert>});
  out->push_back({"push-back", "push a puck back towards the robot to a goal", MakePuckTask<&kPushBackSpec>,
                  MakeExpert<PushExpert>});
  out->push_back({"soccer", "push a ball into a goal frame", Make<Soccer>, MakeExpert<SoccerExpert>});
  out->push_back({"sweep", "sweep a cube off the edge of the table", Make<Sweep>, MakeExpert<SweepExpert>});
  out->push_back({"sweep-into", "sweep a cube into a hole in the table", Make<SweepInto>, MakeExpert<SweepIntoExpert>});
}

}  // namespace plex::envs::sawyer
