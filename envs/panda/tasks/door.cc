// Door: open a latched door (Robosuite's Door with use_latch). A door hangs on a vertical
// hinge in a frame standing on the table and opens towards the side it faces. It has a thumb
// latch: a lever sticks out of the door on a horizontal pivot, and its tail behind the door is
// a latch bar that sits behind a catch on the frame. The door cannot move until the lever is
// pressed down by about 0.26 rad, which lifts the bar over the catch; a spring returns the
// lever. Placement as Robosuite's: offsets x in [0.07, 0.09], y in [-0.01, 0.01] from a point
// to the robot's front right, the door facing the robot's centre line (yaw -pi/2) and turned
// up to 0.25 rad towards the robot; off to the side, it does not hide the arm from the
// agentview camera (a door square in front of the robot would). Success, as Robosuite's: the
// door's hinge angle exceeds 0.3 rad.
#include <algorithm>
#include <cmath>

#include "envs/panda/human.h"
#include "envs/panda/osc.h"
#include "envs/panda/tasks.h"

namespace plex::envs::panda {
namespace {

// Geometry in the frame's coordinates (x: the door's normal, pointing from the side the door
// opens to and the lever sticks out on; y: along the door; z: up from the table). The hinge
// runs up the door's edge at y = -kHingeY, the lever is near the other edge.
constexpr double kHalfT = 0.01;     // door half thickness
constexpr double kHalfW = 0.12;     // door half width
constexpr double kHalfH = 0.16;     // door half height
constexpr double kDoorZ = 0.18;     // door centre height above the table
constexpr double kHingeY = 0.125;   // hinge line: 5 mm beyond the door's edge
constexpr double kPivotY = 0.205;   // the lever's pivot from the hinge line (4 cm in from the free edge)
constexpr double kPivotZ = 0.17;    // lever height above the table
constexpr double kGripR = 0.075;    // the grip point's distance from the pivot along the lever
constexpr double kBarBack = 0.035;  // the latch bar's distance behind the pivot
constexpr double kOpenAngle = 0.3;  // success: hinge angle above this

class DoorTask : public Task {
 public:
  std::string WorldXml() const override {
    const double post_y = kHingeY + 0.015, post_h = 2 * kHalfH + 0.06;
    // the door body's origin is on the hinge line, the lever's on its pivot in the door's mid
    // plane (axis -y: positive angles press the lever down); the latch bar and the catch
    // (contype 4) touch nothing but each other
    return Fmt(R"(    <body name="door_frame" pos="0.08 0 0.8">
      <geom name="frame_base" type="box" pos="0.01 0 0.005" size="0.04 %.3f 0.005" rgba="0.45 0.3 0.2 1"/>
      <geom name="post_hinge" type="box" pos="0 %.3f %.3f" size="0.015 0.015 %.3f" rgba="0.45 0.3 0.2 1"/>
      <geom name="post_latch" type="box" pos="0 %.3f %.3f" size="0.015 0.015 %.3f" rgba="0.45 0.3 0.2 1"/>
      <geom name="lintel" type="box" pos="0 0 %.3f" size="0.015 %.3f 0.015" rgba="0.45 0.3 0.2 1"/>
      <geom name="catch" type="box" pos="0.0195 %.3f %.3f" size="0.0075 0.012 0.006" contype="4" conaffinity="4" rgba="0.7 0.7 0.75 1"/>
      <body name="door" pos="0 %.3f 0">
        <joint name="door_hinge" type="hinge" axis="0 0 1" range="0 1.5" damping="1" frictionloss="0.3" armature="0.01"/>
        <geom name="door" type="box" pos="0 %.3f %.3f" size="%.3f %.3f %.3f" density="400" rgba="0.8 0.62 0.4 1"/>
        <site name="door_center" pos="0 %.3f %.3f" size="0.005" rgba="0 0 0 0"/>
        <body name="handle" pos="0 %.3f %.3f">
          <joint name="handle_hinge" type="hinge" axis="0 -1 0" range="0 0.7" stiffness="0.3" springref="-0.3" damping="0.05" armature="0.001"/>
          <geom name="handle_lever" type="capsule" fromto="-0.005 0 0 -0.1 0 0" size="0.01" mass="0.06" rgba="0.75 0.75 0.8 1"/>
          <geom name="handle_tail" type="box" pos="0.022 0 0" size="0.015 0.006 0.004" mass="0.01" contype="0" conaffinity="0" rgba="0.75 0.75 0.8 1"/>
          <geom name="latch_bar" type="box" pos="%.3f 0.0325 0" size="0.004 0.0325 0.003" mass="0.02" contype="4" conaffinity="4" rgba="0.75 0.75 0.8 1"/>
          <site name="handle_grip" pos="%.3f 0 0" size="0.005" rgba="0 0 0 0"/>
        </body>
      </body>
    </body>
)",
               post_y + 0.015, -post_y, post_h / 2, post_h / 2, post_y, post_h / 2, post_h / 2, post_h + 0.015,
               post_y + 0.015, kHalfW + 0.017, kPivotZ, -kHingeY, kHingeY, kDoorZ, kHalfT, kHalfW, kHalfH, kHingeY,
               kDoorZ, kPivotY, kPivotZ, kBarBack, -kGripR);
  }
  std::string ExtraXml() const override {
    return R"(  <contact>
    <exclude body1="door" body2="door_frame"/>
  </contact>
)";
  }
  void Bind(Scene& s) override {
    frame_ = s.Body("door_frame");
    door_site_ = s.Site("door_center");
    handle_site_ = s.Site("handle_grip");
    hinge_ = s.Joint("door_hinge");
    handle_ = s.Joint("handle_hinge");
  }
  void Reset(Scene& s, Rng& rng) override {
    // Robosuite's offsets about a reference point; Robosuite's own is (-0.2, -0.35), which puts
    // the door at the edge of our agentview: ours is 13 cm nearer the centre line
    s.SetBodyPos(frame_, {-0.2 + rng.Uniform(0.07, 0.09), -0.22 + rng.Uniform(-0.01, 0.01), Info().table_top});
    s.SetBodyQuat(frame_, YawQuat(rng.Uniform(-kPi / 2, -kPi / 2 + 0.25)));
    s.SetQpos(hinge_, 0.0);
    s.SetQpos(handle_, 0.0);
  }
  int ObjectDim() const override { return 14; }
  // door_pos (3), handle_pos (3), door_to_eef_pos (3), handle_to_eef_pos (3), hinge_qpos (1),
  // handle_qpos (1); the "to eef" vectors are object minus eef, like Lift's gripper_to_cube
  std::vector<double> Objects(const Scene& s) const override {
    const Vec3 door = s.SitePos(door_site_), handle = s.SitePos(handle_site_), eef = s.Hand();
    std::vector<double> o(door.begin(), door.end());
    o.insert(o.end(), handle.begin(), handle.end());
    AppendDelta(eef, door, &o);
    AppendDelta(eef, handle, &o);
    o.push_back(s.Qpos(hinge_));
    o.push_back(s.Qpos(handle_));
    return o;
  }
  bool Success(const Scene& s) const override { return s.Qpos(hinge_) > kOpenAngle; }

 private:
  int frame_ = -1, door_site_ = -1, handle_site_ = -1, hinge_ = -1, handle_ = -1;
};

Vec3 RotZ(double a, const Vec3& v) {
  const double c = std::cos(a), s = std::sin(a);
  return {c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]};
}

// The door as the demonstrator reads it from the observation: it knows the door's shape (a
// person sees it) and recovers the leaf's heading from the door centre and the handle.
struct DoorView {
  double heading = 0;  // the leaf's yaw: the frame's yaw plus the hinge angle
  double hinge = 0, lever = 0;
  Vec3 origin{};  // the door body's origin (on the hinge line)
  Vec3 handle{};

  explicit DoorView(const StateView& s) {
    const Vec3 door = s.Obj(0);
    handle = s.Obj(3);
    hinge = s.objects.at(12);
    lever = s.objects.at(13);
    const Vec3 local_door{0, kHingeY, kDoorZ};
    const Vec3 local_grip = GripLocal(lever);
    const double world = std::atan2(handle[1] - door[1], handle[0] - door[0]);
    const double local = std::atan2(local_grip[1] - local_door[1], local_grip[0] - local_door[0]);
    heading = WrapAngle(world - local);
    origin = Sub(door, RotZ(heading, local_door));
  }
  // the grip point in the leaf's frame for a lever angle
  static Vec3 GripLocal(double lever) {
    return {-kGripR * std::cos(lever), kPivotY, kPivotZ - kGripR * std::sin(lever)};
  }
  double Yaw(double hinge_angle) const { return heading - hinge + hinge_angle; }
  // the grip point in the world for a hinge and a lever angle
  Vec3 Grip(double hinge_angle, double lever_angle) const {
    return Add(origin, RotZ(Yaw(hinge_angle), GripLocal(lever_angle)));
  }
};

using Mat3 = std::array<double, 9>;

// A row-major rotation from its three columns.
Mat3 FromColumns(const Vec3& x, const Vec3& y, const Vec3& z) {
  return {x[0], y[0], z[0], x[1], y[1], z[1], x[2], y[2], z[2]};
}

class DoorExpert : public HumanLikeExpert {
 protected:
  enum Phase { kAbove, kDescend, kClose, kPress, kPull, kLetGo };

  void OnReset() override {
    phase_ = kAbove, timer_ = 0, finger_sign_ = 0;
    // how far people press the lever and how wide they swing the door, per episode
    press_to_ = rng().Uniform(0.38, 0.5);
    pull_to_ = rng().Uniform(0.45, 0.8);
  }
  Intent Plan(const StateView& s) override {
    Intent in;
    const DoorView d(s);
    const Vec3 grip = d.handle;
    const bool holding = s.opening > 0.1 && s.opening < 0.8 && Dist(s.eef, grip) < 0.03;
    switch (phase_) {
      case kAbove: {  // above the lever, via the operator's lateral offset while far
        const double far = DistXY(s.eef, grip);
        Vec3 target = Add(grip, {0, 0, traits().hover});
        if (far > 0.06) target = Add(target, traits().approach);
        MoveTo(s.eef, target, 15.0, &in);
        const double err = Orient(s, d.Yaw(d.hinge), d.lever, &in);
        in.action[6] = -1;
        if (far < 0.012 && std::abs(s.eef[2] - target[2]) < 0.03 && err < 0.1) phase_ = kDescend;
        break;
      }
      case kDescend: {  // down around the lever; a misjudged target is corrected close to it
        const bool close = s.eef[2] - grip[2] < 0.03;
        Vec3 target = close ? grip : Add(grip, traits().misjudge);
        target[2] = grip[2] - 0.002;
        MoveTo(s.eef, target, 12.0, &in);
        Orient(s, d.Yaw(d.hinge), d.lever, &in);
        in.action[6] = -1;
        in.fine = true;
        if (Dist(s.eef, grip) < 0.008) phase_ = kClose, timer_ = 0;
        break;
      }
      case kClose:  // counts from when the fingers start to move (the operator may hesitate)
        Orient(s, d.Yaw(d.hinge), d.lever, &in);
        in.action[6] = 1;
        in.fine = true;
        if (s.opening < 0.95 && ++timer_ >= 5) phase_ = kPress;
        break;
      case kPress: {  // press the lever down along its arc, the wrist tilting with it
        // aiming past the target: the spring pushes back
        const double want = std::min(d.lever + 0.25, press_to_ + 0.1);
        MoveTo(s.eef, d.Grip(d.hinge, want), 20.0, &in);
        Orient(s, d.Yaw(d.hinge), want, &in);
        in.action[6] = 1;
        in.fine = true;
        if (!holding)
          phase_ = kLetGo, timer_ = 0;
        else if (d.lever > press_to_ - 0.04)
          phase_ = kPull;
        break;
      }
      case kPull: {  // swing the door open along the handle's arc, the lever held down
        const double want = std::min(d.hinge + 0.15, pull_to_);
        MoveTo(s.eef, d.Grip(want, press_to_), 12.0, &in);
        Orient(s, d.Yaw(want), press_to_, &in);
        in.action[6] = 1;
        if (!holding) phase_ = kLetGo, timer_ = 0;
        break;
      }
      default: {  // the grasp slipped: open, back off upwards and start over
        MoveTo(s.eef, Add(grip, {0, 0, 0.08}), 8.0, &in);
        KeepDown(s.eef_quat, 4.0, &in);
        in.action[6] = -1;
        if (s.opening > 0.9 && ++timer_ >= 3) phase_ = kAbove;
        break;
      }
    }
    return in;
  }

 private:
  // Turns the gripper to hold the lever: fingers closing across it (along the door's face, for
  // a leaf yaw `yaw`), pointing down and tilted with the lever's angle. Returns the remaining
  // rotation angle.
  double Orient(const StateView& s, double yaw, double lever, Intent* in) {
    const Vec3 across = RotZ(yaw, {0, 1, 0});
    // the lever turns about -across: the approach axis (down) tilts with it
    const Vec3 z = RotateAbout({0, 0, -1}, Scale(across, -1.0), lever);
    const Mat3 current =
        FromColumns(Rotate(s.eef_quat, {1, 0, 0}), Rotate(s.eef_quat, {0, 1, 0}), Rotate(s.eef_quat, {0, 0, 1}));
    auto target = [&](double sign) {
      const Vec3 y = Scale(across, sign);
      return FromColumns(Cross(y, z), y, z);
    };
    // the gripper is symmetric: take the nearer finger order once and keep it
    if (finger_sign_ == 0)
      finger_sign_ = RotationAngle(target(1.0), current) <= RotationAngle(target(-1.0), current) ? 1.0 : -1.0;
    const Mat3 want = target(finger_sign_);
    const auto e = OrientationError(want, current);
    for (int i = 0; i < 3; ++i) in->action[3 + i] = std::clamp(4.0 * e[i], -1.0, 1.0);
    return RotationAngle(want, current);
  }

  int phase_ = kAbove, timer_ = 0;
  double finger_sign_ = 0, press_to_ = 0.45, pull_to_ = 0.6;
};

}  // namespace

TaskEntry DoorEntry() {
  return {"Door", "turn the handle down and pull the door open", [] { return std::unique_ptr<Task>(new DoorTask()); },
          [] { return std::unique_ptr<Expert>(new DoorExpert()); }};
}

}  // namespace plex::envs::panda
