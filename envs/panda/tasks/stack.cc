// Stack: put the red cube on the green one (Robosuite's Stack). cubeA (red, half size 0.02 m)
// and cubeB (green, half size 0.025 m) start within +-0.08 m of the table centre, apart, each
// with any yaw. Success, as Robosuite's: cubeA touches cubeB from above (its centre higher
// than cubeB's top face) and the gripper no longer grasps it.
#include <cmath>

#include "envs/panda/human.h"
#include "envs/panda/tasks.h"

namespace plex::envs::panda {
namespace {

constexpr double kHalfA = 0.02;
constexpr double kHalfB = 0.025;
constexpr double kRange = 0.08;
// centres closer than this could overlap at some yaw: circumscribed radii plus a margin
constexpr double kMinApart = (kHalfA + kHalfB) * 1.4142 + 0.01;

class StackTask : public Task {
 public:
  std::string WorldXml() const override {
    return Fmt(R"(    <body name="cubeA" pos="0 0.1 0.82">
      <freejoint name="cubeA_joint"/>
      <geom name="cubeA" type="box" size="%.3f %.3f %.3f" density="800" rgba="0.85 0.15 0.15 1"/>
    </body>
    <body name="cubeB" pos="0 -0.1 0.825">
      <freejoint name="cubeB_joint"/>
      <geom name="cubeB" type="box" size="%.3f %.3f %.3f" density="800" rgba="0.2 0.7 0.25 1"/>
    </body>
)",
               kHalfA, kHalfA, kHalfA, kHalfB, kHalfB, kHalfB);
  }
  void Bind(Scene& s) override {
    cube_a_ = s.Body("cubeA");
    cube_b_ = s.Body("cubeB");
    joint_a_ = s.Joint("cubeA_joint");
    joint_b_ = s.Joint("cubeB_joint");
  }
  void Reset(Scene& s, Rng& rng) override {
    const double top = Info().table_top;
    const Vec3 b{rng.Uniform(-kRange, kRange), rng.Uniform(-kRange, kRange), top + kHalfB};
    Vec3 a;
    do {
      a = {rng.Uniform(-kRange, kRange), rng.Uniform(-kRange, kRange), top + kHalfA};
    } while (DistXY(a, b) < kMinApart);
    s.SetFreePose(joint_a_, a, YawQuat(rng.Uniform(-kPi, kPi)));
    s.SetFreePose(joint_b_, b, YawQuat(rng.Uniform(-kPi, kPi)));
  }
  int ObjectDim() const override { return 23; }
  // cubeA_pos (3), cubeA_quat (4, x y z w), cubeB_pos (3), cubeB_quat (4), gripper_to_cubeA (3),
  // gripper_to_cubeB (3), cubeA_to_cubeB (3)
  std::vector<double> Objects(const Scene& s) const override {
    std::vector<double> o;
    AppendPose(s, cube_a_, &o);
    AppendPose(s, cube_b_, &o);
    const Vec3 a = s.BodyPos(cube_a_), b = s.BodyPos(cube_b_);
    AppendDelta(s.Hand(), a, &o);
    AppendDelta(s.Hand(), b, &o);
    AppendDelta(a, b, &o);
    return o;
  }
  bool Success(const Scene& s) const override {
    const double above = s.BodyPos(cube_a_)[2] - s.BodyPos(cube_b_)[2];
    return above > kHalfB && Touching(s, cube_a_, cube_b_) && !Grasping(s, cube_a_);
  }

 private:
  int cube_a_ = -1, cube_b_ = -1, joint_a_ = -1, joint_b_ = -1;
};

class StackExpert : public HumanLikeExpert {
 protected:
  enum Phase { kApproach, kDescend, kClose, kLift, kCarry, kLower, kRelease, kRetreat };

  void OnReset() override {
    phase_ = kApproach, timer_ = 0;
    // people lift the cube higher or lower before carrying it over
    carry_ = rng().Uniform(0.05, 0.12);
  }
  Intent Plan(const StateView& s) override {
    Intent in;
    const Vec3 a = s.Obj(0), b = s.Obj(7);
    const double grip_yaw = GripperYaw(s.eef_quat);
    KeepDown(s.eef_quat, 4.0, &in);
    // cubeA's bottom just clears cubeB's top at this centre height
    const double stack_z = b[2] + kHalfB + kHalfA + 0.004;
    const bool holding = s.opening > 0.1 && s.opening < 0.75 && Dist(s.eef, a) < 0.03;
    switch (phase_) {
      case kApproach: {  // above cubeA, via the operator's lateral offset while far
        const double far = DistXY(s.eef, a);
        Vec3 target = Add(a, {0, 0, traits().hover});
        if (far > 0.06) target = Add(target, traits().approach);
        MoveTo(s.eef, target, 15.0, &in);
        YawTo(s.eef_quat, NearestQuarterYaw(Yaw(s.ObjQuat(3)), grip_yaw), 2.0, &in);
        in.action[6] = -1;
        if (far < 0.012 && std::abs(s.eef[2] - target[2]) < 0.03) phase_ = kDescend;
        break;
      }
      case kDescend: {  // a misjudged target is noticed and corrected close to the cube
        const bool close = s.eef[2] - a[2] < 0.03;
        Vec3 target = close ? a : Add(a, traits().misjudge);
        target[2] = a[2] - 0.003;
        MoveTo(s.eef, target, 12.0, &in);
        YawTo(s.eef_quat, NearestQuarterYaw(Yaw(s.ObjQuat(3)), grip_yaw), 2.0, &in);
        in.action[6] = -1;
        in.fine = true;
        if (Dist(s.eef, a) < 0.01) phase_ = kClose, timer_ = 0;
        break;
      }
      case kClose:  // counts from when the fingers start to move (the operator may hesitate)
        in.action[6] = 1;
        in.fine = true;
        if (s.opening < 0.95 && ++timer_ >= 5) phase_ = kLift;
        break;
      case kLift: {  // straight up to the carrying height; a missed grasp starts over
        MoveTo(s.eef, {s.eef[0], s.eef[1], stack_z + carry_}, 15.0, &in);
        in.action[6] = 1;
        if (!holding)
          phase_ = kApproach;
        else if (s.eef[2] > stack_z + carry_ - 0.02)
          phase_ = kCarry;
        break;
      }
      case kCarry: {  // over cubeB, turning cubeA to line up with it
        const Vec3 target = Add(s.eef, Sub({b[0], b[1], stack_z + carry_}, a));
        MoveTo(s.eef, target, 15.0, &in);
        AlignCubes(s, &in);
        in.action[6] = 1;
        if (!holding)
          phase_ = kApproach;
        else if (DistXY(a, b) < 0.01)
          phase_ = kLower;
        break;
      }
      case kLower: {  // down onto cubeB, cubeA's centre over cubeB's
        const Vec3 target = Add(s.eef, Sub({b[0], b[1], stack_z - 0.002}, a));
        MoveTo(s.eef, target, 10.0, &in);
        AlignCubes(s, &in);
        in.action[6] = 1;
        in.fine = true;
        if (!holding)
          phase_ = kApproach;
        else if (DistXY(a, b) > 0.02)
          phase_ = kCarry;
        else if (a[2] < stack_z + 0.003)
          phase_ = kRelease, timer_ = 0;
        break;
      }
      case kRelease:
        in.action[6] = -1;
        in.fine = true;
        if (s.opening > 0.6 && ++timer_ >= 2) phase_ = kRetreat;
        break;
      default: {  // up and away; if cubeA fell off, pick it up again
        MoveTo(s.eef, {s.eef[0], s.eef[1], b[2] + 0.15}, 10.0, &in);
        in.action[6] = -1;
        if (a[2] < b[2] + kHalfB && s.eef[2] > a[2] + 0.05) phase_ = kApproach;
        break;
      }
    }
    return in;
  }

 private:
  // turns the held cubeA so its faces line up with cubeB's (quarter-turn symmetry)
  void AlignCubes(const StateView& s, Intent* in) {
    const double yaw_a = Yaw(s.ObjQuat(3)), yaw_b = Yaw(s.ObjQuat(10));
    const double err = WrapAngle(NearestQuarterYaw(yaw_b, yaw_a) - yaw_a);
    const double grip_yaw = GripperYaw(s.eef_quat);
    YawTo(s.eef_quat, grip_yaw + err, 2.0, in);
  }

  int phase_ = kApproach, timer_ = 0;
  double carry_ = 0.08;
};

}  // namespace

TaskEntry StackEntry() {
  return {"Stack", "stack the red cube on the green cube", [] { return std::unique_ptr<Task>(new StackTask()); },
          [] { return std::unique_ptr<Expert>(new StackExpert()); }};
}

}  // namespace plex::envs::panda
