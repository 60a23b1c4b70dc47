// Articulated-object tasks: door-lock, door-unlock, door-open, door-close, drawer-open,
// drawer-close, window-open, window-close.
//
// Every task here is one static root body (moved at reset) carrying one hinge or slide joint.
// A site on the moving part (lever tip, handle) is object 1; the goal is where that site is
// when the joint is at its goal value, so success is a distance between the two.
#include <algorithm>
#include <cmath>
#include <memory>
#include <utility>

#include "envs/sawyer/tasks.h"

namespace plex::envs::sawyer {
namespace {

// One articulated object: its MJCF (a root body named `root`, a joint, a site on the moving
// part whose body is `body`), where the root may be placed, and the joint's start and goal.
struct Articulation {
  std::string xml;
  std::string root, joint, site, body;
  Vec3 low, high;  // root position box
  double q_start = 0, q_goal = 0;
  bool x_only = false;  // success on the x distance only (else the 3-D distance)
  double threshold = 0.05;
};

class ArticulatedTask : public Task {
 public:
  explicit ArticulatedTask(Articulation a) : a_(std::move(a)) {}
  std::string WorldXml() const override { return a_.xml; }
  void Bind(Scene& s) override {
    root_ = s.Body(a_.root);
    joint_ = s.Joint(a_.joint);
    site_ = s.Site(a_.site);
    body_ = s.Body(a_.body);
  }
  void Reset(Scene& s, Rng& rng) override {
    Vec3 p;
    for (int i = 0; i < 3; ++i) p[i] = rng.Uniform(a_.low[i], a_.high[i]);
    s.SetBodyPos(root_, p);
    // the goal is the site's position at the goal joint value
    s.SetQpos(joint_, a_.q_goal);
    mj_kinematics(s.model(), s.data());
    goal_ = s.SitePos(site_);
    s.SetQpos(joint_, a_.q_start);
    s.SetGoalMarker(goal_);
  }
  ObjectState Objects(const Scene& s) const override {
    ObjectState o;
    o.pos1 = s.SitePos(site_);
    o.quat1 = s.BodyQuat(body_);
    return o;
  }
  Vec3 Goal(const Scene&) const override { return goal_; }
  bool Success(const Scene& s) const override {
    const Vec3 h = s.SitePos(site_);
    const double d = a_.x_only ? std::abs(h[0] - goal_[0]) : Dist(h, goal_);
    return d < a_.threshold;
  }

 private:
  Articulation a_;
  int root_ = -1, joint_ = -1, site_ = -1, body_ = -1;
  Vec3 goal_{0, 0, 0};
};

// Experts: Meta-World style, delta = p * (target - hand) with p 25.
constexpr double kP = 25.0;
constexpr double kOpen = -1.0, kClose = 1.0;

// ---------------------------------------------------------------------------------------------
// door-lock / door-unlock: a door panel (static) with a lock lever on a hinge on its face. The
// lever points outward (-x, past the door's left edge, so the corner camera sees it) when
// unlocked and hangs straight down when locked; the lock tip site is object 1.

const Vec3 kLockTip{-0.07, 0, 0};  // the tip site in the lever frame (as in the MJCF)
const Vec3 kLockAxis{0, -1, 0};    // +angle turns the tip from -x down to -z

std::string DoorLockXml() {
  return R"(    <body name="doorlock_door" pos="0 0.82 0">
      <geom name="doorlock_panel" type="box" pos="0 0 0.15" size="0.12 0.02 0.15" rgba="0.55 0.65 0.82 1"/>
      <geom name="doorlock_post" type="box" pos="0.135 0 0.16" size="0.015 0.03 0.16" rgba="0.35 0.3 0.28 1"/>
      <geom name="doorlock_keeper" type="box" pos="-0.1 -0.025 0.075" size="0.012 0.005 0.012" rgba="0.2 0.2 0.2 1" contype="0" conaffinity="0"/>
      <body name="doorlock_lever" pos="-0.1 -0.05 0.16">
        <joint name="doorlock_lever" type="hinge" axis="0 -1 0" range="0 1.5708" damping="0.05" frictionloss="0.1"/>
        <geom name="doorlock_hub" type="cylinder" fromto="0 0.03 0 0 -0.008 0" size="0.016" rgba="0.15 0.15 0.15 1" contype="0" conaffinity="0"/>
        <geom name="doorlock_bar" type="capsule" fromto="-0.025 0 0 -0.085 0 0" size="0.01" density="50" rgba="0.95 0.75 0.1 1"/>
        <site name="doorlock_tip" pos="-0.07 0 0" size="0.004" rgba="0 0 0 0"/>
      </body>
    </body>
)";
}

Articulation DoorLock(bool unlock) {
  Articulation a;
  a.xml = DoorLockXml();
  a.root = "doorlock_door", a.joint = "doorlock_lever", a.site = "doorlock_tip", a.body = "doorlock_lever";
  a.low = {-0.1, 0.80, 0}, a.high = {0.1, 0.85, 0};
  a.q_start = unlock ? kPi / 2 : 0;
  a.q_goal = unlock ? 0 : kPi / 2;
  a.x_only = unlock;  // door-unlock: the tip x within 0.02 of the unlocked tip
  a.threshold = 0.02;
  return a;
}

// A point in the lever's plane given in polar coordinates about the hinge: angle 0 is the
// unlocked direction (-x), pi/2 straight down.
Vec3 LockPolar(const Vec3& hinge, double rho, double phi) {
  return {hinge[0] - rho * std::cos(phi), hinge[1], hinge[2] - rho * std::sin(phi)};
}

// The fingers are closed into one compact pusher. Lock: from above the lever, push it down
// along a chord to a point just outside the hanging lever. Unlock: from inside (door side) of
// the hanging lever, push it outward and up to a point under the horizontal lever. If the hand
// is on the wrong side of the lever it backs off in -y and comes in again, so noise is safe.
std::vector<double> DoorLockExpert(const StateView& o, bool unlock) {
  const Vec3 hinge = Sub(o.pos1, Rotate(o.quat1, kLockTip));
  const double theta = AngleAbout(o.quat1, kLockAxis);
  const double u = hinge[0] - o.hand[0], w = hinge[2] - o.hand[2];
  const double phi = std::atan2(w, u), rho = std::sqrt(u * u + w * w);
  // approach points >= 0.035 m off the lever line: the pads (0.016 half-width) and the bar
  // (0.01 radius) stay apart anywhere within 0.02 m of them
  const Vec3 pre = unlock ? LockPolar(hinge, 0.06, theta + 0.9) : LockPolar(hinge, 0.065, theta - 0.6);
  const Vec3 push =
      unlock ? Vec3{hinge[0] - 0.04, hinge[1], hinge[2] - 0.095} : Vec3{hinge[0] - 0.03, hinge[1], hinge[2] - 0.06};
  const bool pushing_side =
      unlock ? (phi > theta + 0.05 && rho > 0.03 && rho < 0.13) : (phi < theta - 0.05 && rho > 0.03 && rho < 0.11);
  const bool y_in = std::abs(o.hand[1] - hinge[1]) < 0.015;
  if (y_in && pushing_side) return MoveTo(o.hand, push, kP, kClose);
  const bool xz_at_pre = std::hypot(o.hand[0] - pre[0], o.hand[2] - pre[2]) < 0.02;
  if (xz_at_pre) return MoveTo(o.hand, pre, kP, kClose);
  return MoveTo(o.hand, {pre[0], hinge[1] - 0.07, pre[2]}, kP, kClose);
}

std::vector<double> LockExpert(const StateView& o) { return DoorLockExpert(o, false); }
std::vector<double> UnlockExpert(const StateView& o) { return DoorLockExpert(o, true); }

// ---------------------------------------------------------------------------------------------
// door-open / door-close: a door leaf on a vertical hinge in a static frame, with an L-shaped
// handle near its free edge: a short arm out of the face and a post rising above the leaf's top
// edge. The closed fingers push the post along the door's arc from behind (open: from the door
// side, pulling it toward the robot; close: from the front); the hand stays above the leaf, so
// it never meets the leaf as the door turns. Opening swings the free edge 90 degrees toward
// the robot.

const Vec3 kDoorGrip{-0.2, -0.06, 0.215};  // handle site (the post's middle) in the leaf frame, as in the MJCF
const Vec3 kDoorAxis{0, 0, 1};
constexpr double kDoorSafeZ = 0.3;  // the hand's travel height, above the post

std::string DoorXml() {
  return R"(    <body name="door_frame" pos="0 0.9 0">
      <geom name="door_post" type="box" pos="0.165 0 0.11" size="0.015 0.025 0.11" rgba="0.35 0.3 0.28 1"/>
      <body name="door_leaf" pos="0.13 0 0">
        <joint name="door_hinge" type="hinge" axis="0 0 1" range="0 1.65" damping="0.5"/>
        <geom name="door_panel" type="box" pos="-0.125 0 0.1" size="0.12 0.015 0.1" rgba="0.45 0.6 0.8 1" density="200"/>
        <geom name="door_arm" type="capsule" fromto="-0.2 -0.015 0.17 -0.2 -0.06 0.17" size="0.01" rgba="0.95 0.75 0.1 1"/>
        <geom name="door_grip" type="capsule" fromto="-0.2 -0.06 0.17 -0.2 -0.06 0.24" size="0.01" rgba="0.95 0.75 0.1 1"/>
        <site name="door_handle" pos="-0.2 -0.06 0.215" size="0.004" rgba="0 0 0 0"/>
      </body>
    </body>
)";
}

Articulation Door(bool close) {
  Articulation a;
  a.xml = DoorXml();
  a.root = "door_frame", a.joint = "door_hinge", a.site = "door_handle", a.body = "door_leaf";
  a.low = {0.0, 0.85, 0}, a.high = {0.1, 0.95, 0};
  a.q_start = close ? kPi / 2 : 0;
  a.q_goal = close ? 0 : kPi / 2;
  a.x_only = !close;  // door-open: the handle x within 0.08 of the open handle
  a.threshold = 0.08;
  return a;
}

// Works in the leaf frame: the hand belongs just behind the post along the arc's tangent (the
// closed pads touch the post 0.026 from its axis). Engaged, it aims a bounded step further
// along the arc; otherwise it comes back to a point behind the post, from above if it is not
// already behind it.
std::vector<double> DoorExpert(const StateView& o) {
  const Vec3 hinge = Sub(o.pos1, Rotate(o.quat1, kDoorGrip));
  const double alpha = AngleAbout(o.quat1, kDoorAxis);
  const Vec3 g = Sub(o.goal, hinge);
  const double alpha_goal = std::atan2(g[1], g[0]) - std::atan2(kDoorGrip[1], kDoorGrip[0]);
  const double sgn = alpha_goal > kPi / 4 ? 1.0 : -1.0;  // the open goal is 90 degrees, closed 0
  const double r = std::hypot(kDoorGrip[0], kDoorGrip[1]);
  const Vec3 tangent{-kDoorGrip[1] / r * sgn, kDoorGrip[0] / r * sgn, 0};  // direction of travel
  const Vec3 radial{kDoorGrip[0] / r, kDoorGrip[1] / r, 0};
  auto behind = [&](double gap) {
    return Vec3{kDoorGrip[0] - gap * tangent[0], kDoorGrip[1] - gap * tangent[1], kDoorGrip[2]};
  };
  const Quat q_inv{o.quat1[0], -o.quat1[1], -o.quat1[2], -o.quat1[3]};
  const Vec3 d = Sub(Rotate(q_inv, Sub(o.hand, hinge)), kDoorGrip);
  const double along = d[0] * tangent[0] + d[1] * tangent[1];
  const double across = d[0] * radial[0] + d[1] * radial[1];
  if (along > -0.06 && along < -0.012 && std::abs(across) < 0.025 && std::abs(d[2]) < 0.02) {
    const double next = alpha + sgn * std::min(0.15, std::abs(alpha_goal - alpha));
    return MoveTo(o.hand, Add(hinge, Rotate(YawQuat(next), behind(0.026))), kP, kClose);
  }
  // from behind the post the hand can head straight for the approach point without meeting it
  const Vec3 pre = Add(hinge, Rotate(o.quat1, behind(0.045)));
  if (along < -0.02 && DistXY(o.hand, pre) < 0.06) return MoveTo(o.hand, pre, kP, kClose);
  if (o.hand[2] < kDoorSafeZ - 0.02) return MoveTo(o.hand, {o.hand[0], o.hand[1], kDoorSafeZ}, kP, kClose);
  return MoveTo(o.hand, {pre[0], pre[1], kDoorSafeZ}, kP, kClose);
}

// ---------------------------------------------------------------------------------------------
// drawer-open / drawer-close: a drawer sliding out of a static cabinet toward the robot, with
// a bar handle on two posts. Open: hook the closed fingers behind the bar and pull 0.2 m.
// Close: the drawer starts 0.15 m out; push the bar back in. The case and the drawer body
// overlap, and a static parent does not filter contacts with its child, so both get contype 2,
// conaffinity 1: they skip each other but still touch the hand and the table.

std::string DrawerXml() {
  return R"(    <body name="drawer_cabinet" pos="0 0.9 0">
      <geom name="drawer_case" type="box" pos="0 0 0.09" size="0.1 0.1 0.09" rgba="0.25 0.45 0.3 1" contype="2" conaffinity="1"/>
      <body name="drawer_box" pos="0 0 0.09">
        <joint name="drawer_slide" type="slide" axis="0 -1 0" range="0 0.2" damping="5"/>
        <geom name="drawer_body" type="box" pos="0 -0.005 0" size="0.09 0.097 0.06" rgba="0.9 0.55 0.2 1" density="200" contype="2" conaffinity="1"/>
        <geom name="drawer_post_l" type="box" pos="-0.05 -0.13 0" size="0.006 0.028 0.006" rgba="0.15 0.15 0.15 1"/>
        <geom name="drawer_post_r" type="box" pos="0.05 -0.13 0" size="0.006 0.028 0.006" rgba="0.15 0.15 0.15 1"/>
        <geom name="drawer_bar" type="capsule" fromto="-0.056 -0.16 0 0.056 -0.16 0" size="0.008" rgba="0.15 0.15 0.15 1"/>
        <site name="drawer_handle" pos="0 -0.16 0" size="0.004" rgba="0 0 0 0"/>
      </body>
    </body>
)";
}

Articulation Drawer(bool close) {
  Articulation a;
  a.xml = DrawerXml();
  a.root = "drawer_cabinet", a.joint = "drawer_slide", a.site = "drawer_handle", a.body = "drawer_box";
  a.low = {-0.1, 0.9, 0}, a.high = {0.1, 0.9, 0};
  a.q_start = close ? 0.15 : 0;
  a.q_goal = close ? 0 : 0.2;
  a.threshold = close ? 0.055 : 0.03;
  return a;
}

// The slot between the bar and the drawer front is 0.05 deep; the pads (0.024 thick) go in at
// its middle, 0.033 behind the bar's axis, and touch the bar 0.02 behind it when pulling.
std::vector<double> DrawerOpenExpert(const StateView& o) {
  const Vec3& h = o.pos1;
  const Vec3 hook{h[0], h[1] + 0.033, h[2] - 0.008};
  const double dx = o.hand[0] - hook[0], dy = o.hand[1] - hook[1];
  const bool low = o.hand[2] < hook[2] + 0.02;
  if (low && std::abs(dx) < 0.03 && dy > -0.02 && dy < 0.015)
    return MoveTo(o.hand, {o.goal[0], o.goal[1] + 0.02, hook[2]}, kP, kClose);  // handle onto goal
  if (std::abs(dx) < 0.025 && std::abs(dy) < 0.013) return MoveTo(o.hand, hook, kP, kClose);
  if (o.hand[2] < h[2] + 0.025) return MoveTo(o.hand, {o.hand[0], o.hand[1], h[2] + 0.05}, kP, kClose);
  return MoveTo(o.hand, {hook[0], hook[1], h[2] + 0.05}, kP, kClose);
}

std::vector<double> DrawerCloseExpert(const StateView& o) {
  const Vec3& h = o.pos1;
  const bool in_front =
      std::abs(o.hand[0] - h[0]) < 0.02 && o.hand[1] < h[1] - 0.015 && std::abs(o.hand[2] - h[2]) < 0.02;
  if (!in_front) return MoveTo(o.hand, {h[0], h[1] - 0.03, h[2]}, kP, kClose);
  return MoveTo(o.hand, {o.goal[0], o.goal[1] - 0.018, h[2]}, kP, kClose);
}

// ---------------------------------------------------------------------------------------------
// window-open / window-close: a pane sliding 0.2 m along x in a static frame, with a short
// vertical grip standing off its front. Open slides it to +x, close back to -x.

std::string WindowXml() {
  return R"(    <body name="window_frame" pos="0 0.8 0">
      <geom name="window_sill" type="box" pos="0.1 0 0.02" size="0.23 0.02 0.02" rgba="0.9 0.9 0.86 1"/>
      <geom name="window_lintel" type="box" pos="0.1 0 0.28" size="0.23 0.02 0.02" rgba="0.9 0.9 0.86 1"/>
      <geom name="window_jamb_l" type="box" pos="-0.115 0 0.15" size="0.015 0.02 0.11" rgba="0.9 0.9 0.86 1"/>
      <geom name="window_jamb_r" type="box" pos="0.315 0 0.15" size="0.015 0.02 0.11" rgba="0.9 0.9 0.86 1"/>
      <body name="window_pane" pos="0 0 0.15">
        <joint name="window_slide" type="slide" axis="1 0 0" range="0 0.2" damping="5"/>
        <geom name="window_glass" type="box" size="0.1 0.006 0.1" rgba="0.5 0.75 0.95 1" density="200"/>
        <geom name="window_grip_base" type="box" pos="0 -0.025 0" size="0.006 0.02 0.025" rgba="0.15 0.15 0.15 1"/>
        <geom name="window_grip" type="capsule" fromto="0 -0.045 -0.03 0 -0.045 0.03" size="0.01" rgba="0.15 0.15 0.15 1"/>
        <site name="window_handle" pos="0 -0.045 0" size="0.004" rgba="0 0 0 0"/>
      </body>
    </body>
)";
}

Articulation Window(bool close) {
  Articulation a;
  a.xml = WindowXml();
  a.root = "window_frame", a.joint = "window_slide", a.site = "window_handle", a.body = "window_pane";
  a.low = {-0.1, 0.7, 0}, a.high = {0.1, 0.9, 0};
  a.q_start = close ? 0.2 : 0;
  a.q_goal = close ? 0 : 0.2;
  a.x_only = true;
  a.threshold = 0.05;
  return a;
}

// Come in from the front beside the grip (on the side away from the goal), then push it along
// x; the closed pads touch the grip 0.026 from its axis. The approach point is 0.045 from the
// axis, so anywhere within 0.015 of it the pads clear the grip while moving in y.
std::vector<double> WindowExpert(const StateView& o) {
  const Vec3& h = o.pos1;
  const double dir = o.goal[0] > h[0] ? 1.0 : -1.0;
  const double z = h[2] + 0.01;  // pads over the grip, palm above it
  const double trailing = dir * (h[0] - o.hand[0]);
  if (std::abs(o.hand[1] - h[1]) < 0.02 && std::abs(o.hand[2] - z) < 0.025 && trailing > 0.015 && trailing < 0.08)
    return MoveTo(o.hand, {o.goal[0] - dir * 0.026, h[1], z}, kP, kClose);
  const Vec3 side{h[0] - dir * 0.045, h[1], z};
  if (std::hypot(o.hand[0] - side[0], o.hand[2] - side[2]) < 0.015) return MoveTo(o.hand, side, kP, kClose);
  // otherwise line up in front of the grip, where the pads cannot touch it
  return MoveTo(o.hand, {side[0], std::min(o.hand[1], h[1] - 0.04), z}, kP, kClose);
}

}  // namespace

void AddDoorDrawerTasks(std::vector<TaskEntry>* out) {
  out->push_back({"door-lock", "turn the lock lever on a door face down to locked",
                  [] { return std::unique_ptr<Task>(new ArticulatedTask(DoorLock(false))); },
                  [] { return std::unique_ptr<Expert>(new FunctionExpert(LockExpert)); }});
  out->push_back({"door-unlock", "push the hanging lock lever on a door face back up to unlocked",
                  [] { return std::unique_ptr<Task>(new ArticulatedTask(DoorLock(true))); },
                  [] { return std::unique_ptr<Expert>(new FunctionExpert(UnlockExpert)); }});
  out->push_back({"door-open", "pull a hinged door open by its handle, 90 degrees toward the robot",
                  [] { return std::unique_ptr<Task>(new ArticulatedTask(Door(false))); },
                  [] { return std::unique_ptr<Expert>(new FunctionExpert(DoorExpert)); }});
  out->push_back({"door-close", "push an open hinged door shut by its handle",
                  [] { return std::unique_ptr<Task>(new ArticulatedTask(Door(true))); },
                  [] { return std::unique_ptr<Expert>(new FunctionExpert(DoorExpert)); }});
  out->push_back({"drawer-open", "pull a drawer 0.2 m out of its cabinet by the handle",
                  [] { return std::unique_ptr<Task>(new ArticulatedTask(Drawer(false))); },
                  [] { return std::unique_ptr<Expert>(new FunctionExpert(DrawerOpenExpert)); }});
  out->push_back({"drawer-close", "push an open drawer back into its cabinet",
                  [] { return std::unique_ptr<Task>(new ArticulatedTask(Drawer(true))); },
                  [] { return std::unique_ptr<Expert>(new FunctionExpert(DrawerCloseExpert)); }});
  out->push_back({"window-open", "slide a window pane 0.2 m open by its grip",
                  [] { return std::unique_ptr<Task>(new ArticulatedTask(Window(false))); },
                  [] { return std::unique_ptr<Expert>(new FunctionExpert(WindowExpert)); }});
  out->push_back({"window-close", "slide an open window pane shut by its grip",
                  [] { return std::unique_ptr<Task>(new ArticulatedTask(Window(true))); },
                  [] { return std::unique_ptr<Expert>(new FunctionExpert(WindowExpert)); }});
}

}  // namespace plex::envs::sawyer
