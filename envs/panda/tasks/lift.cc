// Lift: pick up a cube and raise it (Robosuite's Lift). The cube (half size 0.020-0.022 m)
// starts within +-0.03 m of the table centre with any yaw; success when its centre is more
// than 0.04 m above the table top.
#include <cmath>

#include "envs/panda/human.h"
#include "envs/panda/tasks.h"

namespace plex::envs::panda {
namespace {

class LiftTask : public Task {
 public:
  std::string WorldXml() const override {
    return R"(    <body name="cube" pos="0 0 0.82">
      <freejoint name="cube_joint"/>
      <geom name="cube" type="box" size="0.021 0.021 0.021" density="800" friction="1 0.005 0.0001" rgba="0.85 0.15 0.15 1"/>
    </body>
)";
  }
  void Bind(Scene& s) override {
    cube_ = s.Body("cube");
    joint_ = s.Joint("cube_joint");
    geom_ = s.Geom("cube");
  }
  void Reset(Scene& s, Rng& rng) override {
    half_ = rng.Uniform(0.020, 0.022);
    mjModel* m = s.model();
    for (int i = 0; i < 3; ++i) m->geom_size[3 * geom_ + i] = half_;
    m->geom_rbound[geom_] = half_ * std::sqrt(3.0);
    const Vec3 p{rng.Uniform(-0.03, 0.03), rng.Uniform(-0.03, 0.03), Info().table_top + half_};
    s.SetFreePose(joint_, p, YawQuat(rng.Uniform(-kPi, kPi)));
  }
  int ObjectDim() const override { return 10; }
  // cube_pos (3), cube_quat (4, x y z w), gripper_to_cube_pos (3)
  std::vector<double> Objects(const Scene& s) const override {
    std::vector<double> o;
    AppendPose(s, cube_, &o);
    AppendDelta(s.Hand(), s.BodyPos(cube_), &o);
    return o;
  }
  bool Success(const Scene& s) const override { return s.BodyPos(cube_)[2] > Info().table_top + 0.04; }

 private:
  int cube_ = -1, joint_ = -1, geom_ = -1;
  double half_ = 0.021;
};

class LiftExpert : public HumanLikeExpert {
 protected:
  void OnReset() override { phase_ = 0, timer_ = 0; }
  Intent Plan(const StateView& s) override {
    Intent in;
    const Vec3 cube = s.Obj(0);
    const double yaw = NearestQuarterYaw(Yaw(s.ObjQuat(3)), GripperYaw(s.eef_quat));
    KeepDown(s.eef_quat, 4.0, &in);
    switch (phase_) {
      case 0: {  // approach above the cube, via the operator's lateral offset while far
        const double far = DistXY(s.eef, cube);
        Vec3 target = Add(cube, {0, 0, traits().hover});
        if (far > 0.06) target = Add(target, traits().approach);
        MoveTo(s.eef, target, 15.0, &in);
        YawTo(s.eef_quat, yaw, 2.0, &in);
        in.action[6] = -1;
        if (far < 0.012 && std::abs(s.eef[2] - target[2]) < 0.03) phase_ = 1;
        break;
      }
      case 1: {  // descend; a misjudged target is noticed and corrected close to the cube
        const bool close = s.eef[2] - cube[2] < 0.03;
        Vec3 target = close ? cube : Add(cube, traits().misjudge);
        target[2] = cube[2] - 0.003;
        MoveTo(s.eef, target, 12.0, &in);
        YawTo(s.eef_quat, yaw, 2.0, &in);
        in.action[6] = -1;
        in.fine = true;
        if (Dist(s.eef, Vec3{cube[0], cube[1], cube[2]}) < 0.01) phase_ = 2, timer_ = 0;
        break;
      }
      case 2:  // close
        in.action[6] = 1;
        in.fine = true;
        if (++timer_ >= 6) phase_ = 3;
        break;
      default: {  // lift; if the cube stayed behind, open and try again
        MoveTo(s.eef, {cube[0], cube[1], 0.8 + 0.15}, 15.0, &in);
        in.action[6] = 1;
        if (s.eef[2] - cube[2] > 0.04) phase_ = 0;
        break;
      }
    }
    return in;
  }

 private:
  int phase_ = 0, timer_ = 0;
};

}  // namespace

TaskEntry LiftEntry() {
  return {"Lift", "pick up the cube and lift it 4 cm", [] { return std::unique_ptr<Task>(new LiftTask()); },
          [] { return std::unique_ptr<Expert>(new LiftExpert()); }};
}

}  // namespace plex::envs::panda
