// NutAssemblyRound / NutAssemblySquare: Robosuite's NutAssemblySingle with one nut. Two pegs
// stand on the table, a square one at (0.23, 0.10) and a round one at (0.23, -0.10), 0.1 m
// tall, 0.015 m half-width. The nut (a ring of 4 or 8 boxes around a 0.03 m half-width hole,
// 2.4 cm thick, with a 3 cm wide handle sticking out 6 cm along its x axis; about 0.07 kg)
// starts at x in [-0.115, -0.11] and y in [0.11, 0.225] (square) or [-0.225, -0.11] (round),
// any yaw. The nut is grasped by its handle, carried over its own peg and dropped onto it.
// Success (Robosuite's on_peg): the nut's centre is within 0.03 m of its peg's axis in xy and
// less than 0.05 m above the table top.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "envs/panda/human.h"
#include "envs/panda/tasks.h"

namespace plex::envs::panda {
namespace {

constexpr double kNutHalfHeight = 0.012;
constexpr double kHoleHalf = 0.03;      // the hole's half-width (square) / inner apothem (round)
constexpr double kWallHalf = 0.005;     // half the ring wall's thickness
constexpr double kHandleStart = 0.036;  // the handle runs along the nut's x from here...
constexpr double kHandleEnd = 0.10;     // ...to here
constexpr double kHandleHalfWidth = 0.015;
constexpr double kGraspX = 0.07;     // where the demonstrator grips the handle (nut frame x)
constexpr int kRoundSides = 8;       // the round nut's ring: an octagon of boxes
constexpr double kNutDensity = 600;  // about 0.07 kg
// Hard nut contacts (the nut's solver parameters win the mix): with MuJoCo's default soft
// friction the handle turns slowly in the pads under the ring's weight (2 cm sag per 100 steps).
constexpr char kNutContact[] = R"(solref="0.01 1" solimp="0.99 0.99 0.001" solmix="100")";
constexpr double kPegX = 0.23, kPegY = 0.10;  // the square peg at +y, the round one at -y
constexpr double kPegHalf = 0.015;
constexpr double kPegHeight = 0.10;

struct NutSpec {
  bool round = false;
  const char* nut = "";       // body name
  double peg_y = 0;           // its peg's y
  double y_lo = 0, y_hi = 0;  // the nut's reset range in y
  const char* rgba = "";
};

const NutSpec kSquare{false, "square_nut", kPegY, 0.11, 0.225, "0.85 0.65 0.2 1"};
const NutSpec kRound{true, "round_nut", -kPegY, -0.225, -0.11, "0.55 0.55 0.62 1"};

// The pose of `body` in the tcp frame (Robosuite's {nut}_to_{eef}_pos / _quat).
void AppendPoseInHand(const Scene& s, int tcp_site, int body, std::vector<double>* out) {
  const mjData* d = s.data();
  mjtNum hand_q[4], inv_q[4], rel_q[4], obj_q[4], delta[3], rel_p[3];
  mju_mat2Quat(hand_q, d->site_xmat + 9 * tcp_site);
  mju_negQuat(inv_q, hand_q);
  const Quat q = s.BodyQuat(body);
  for (int i = 0; i < 4; ++i) obj_q[i] = q[i];
  mju_mulQuat(rel_q, inv_q, obj_q);
  const Vec3 p = s.BodyPos(body), h = s.SitePos(tcp_site);
  for (int i = 0; i < 3; ++i) delta[i] = p[i] - h[i];
  mju_rotVecQuat(rel_p, delta, inv_q);
  out->insert(out->end(), {rel_p[0], rel_p[1], rel_p[2], rel_q[1], rel_q[2], rel_q[3], rel_q[0]});
}

class NutTask : public Task {
 public:
  explicit NutTask(const NutSpec& spec) : spec_(spec), peg_{kPegX, spec.peg_y, Info().table_top + kPegHeight / 2} {}

  std::string WorldXml() const override {
    const double top = Info().table_top, h = kNutHalfHeight;
    const double peg_z = top + kPegHeight / 2;
    std::string xml = Fmt(
        R"(    <geom name="peg_square" type="box" pos="%.4f %.4f %.4f" size="%.4f %.4f %.4f" rgba="0.75 0.55 0.15 1"/>
    <geom name="peg_round" type="cylinder" pos="%.4f %.4f %.4f" size="%.4f %.4f" rgba="0.45 0.45 0.5 1"/>
    <body name="%s" pos="-0.11 %.4f %.4f">
      <freejoint name="nut_joint"/>
)",
        kPegX, kPegY, peg_z, kPegHalf, kPegHalf, kPegHeight / 2, kPegX, -kPegY, peg_z, kPegHalf, kPegHeight / 2,
        spec_.nut, 0.5 * (spec_.y_lo + spec_.y_hi), top + h);
    // every part of the nut: a box at (x, y) turned by `yaw` about z
    auto box = [&](const char* name, double x, double y, double yaw, double sx, double sy) {
      xml += Fmt(
          R"(      <geom %s type="box" pos="%.5f %.5f 0" euler="0 0 %.5f" size="%.5f %.5f %.4f" density="%g" %s rgba="%s"/>
)",
          name, x, y, yaw, sx, sy, h, kNutDensity, kNutContact, spec_.rgba);
    };
    const double mid = kHoleHalf + kWallHalf;  // the wall's centre line
    if (spec_.round) {
      // an octagon: each side tangential at apothem `mid`, long enough to close the corners
      const double half_len = (kHoleHalf + 2 * kWallHalf) * std::tan(kPi / kRoundSides);
      for (int k = 0; k < kRoundSides; ++k) {
        const double a = 2 * kPi * k / kRoundSides;
        box("", mid * std::cos(a), mid * std::sin(a), a, kWallHalf, half_len);
      }
    } else {
      for (int k = 0; k < 4; ++k) {
        const double a = kPi / 2 * k;
        box("", mid * std::cos(a), mid * std::sin(a), a, kWallHalf, mid + kWallHalf);
      }
    }
    box("name=\"nut_handle\"", 0.5 * (kHandleStart + kHandleEnd), 0, 0, 0.5 * (kHandleEnd - kHandleStart),
        kHandleHalfWidth);
    xml += "    </body>\n";
    return xml;
  }
  void Bind(Scene& s) override {
    nut_ = s.Body(spec_.nut);
    joint_ = s.Joint("nut_joint");
    tcp_ = s.Site("tcp");
  }
  void Reset(Scene& s, Rng& rng) override {
    const Vec3 p{rng.Uniform(-0.115, -0.11), rng.Uniform(spec_.y_lo, spec_.y_hi), Info().table_top + kNutHalfHeight};
    s.SetFreePose(joint_, p, YawQuat(rng.Uniform(-kPi, kPi)));
  }
  int ObjectDim() const override { return 17; }
  // nut_pos (3), nut_quat (4, x y z w), nut_to_eef_pos (3) and nut_to_eef_quat (4): the nut's
  // pose in the tcp frame, peg_pos (3: the peg's centre)
  std::vector<double> Objects(const Scene& s) const override {
    std::vector<double> o;
    AppendPose(s, nut_, &o);
    AppendPoseInHand(s, tcp_, nut_, &o);
    o.insert(o.end(), peg_.begin(), peg_.end());
    return o;
  }
  bool Success(const Scene& s) const override {
    const Vec3 p = s.BodyPos(nut_);
    return DistXY(p, peg_) < 0.03 && p[2] < Info().table_top + 0.05;
  }

 private:
  NutSpec spec_;
  int nut_ = -1, joint_ = -1, tcp_ = -1;
  Vec3 peg_;  // the peg's centre
};

// The arm's wrist (joint 7) turns the gripper about the vertical: it falls as the gripper's yaw
// rises and rises with the arm's swing about its base. The operator keeps a turn from running
// it into its +-2.9 rad stop by turning the other way round (the estimate is within about
// 0.5 rad of the joint; over 80 demos the wrist stayed within +-2.46 rad).
constexpr double kWristStart = kPi / 4;  // its rest angle (InitQpos)
constexpr double kWristSafe = 2.5;

// The arm's swing about its base towards a point.
double Azimuth(const Vec3& p) { return std::atan2(p[1], p[0] + 0.56); }

// Grips the handle across its width, lifts the nut above the pegs, turns the handle back
// towards the robot where it points past the pegs (the nut centre swings about the hand by the
// grasp offset), carries the nut over its peg, lines the hole up and lowers it.
class NutExpert : public HumanLikeExpert {
 protected:
  void OnReset() override {
    phase_ = 0, timer_ = 0;
    tracking_ = false, grasp_chosen_ = false;
    // how high above the peg top this operator carries the nut bottom
    clearance_ = 0.015 + 0.4 * traits().hover;
    // how far a handle may point away from the robot before this operator turns it (the cos of
    // its heading from the base's direction; the arm's reach needs it below -0.35)
    max_cos_ = rng().Uniform(-0.75, -0.4);
    // some operators click the gripper once too early, above the handle, and have to retry
    early_close_ = rng().Uniform() < 0.15;
  }
  Intent Plan(const StateView& s) override {
    Intent in;
    const Vec3 nut = s.Obj(0), peg = s.Obj(14);
    const double yaw = Yaw(s.ObjQuat(3)), hand_yaw = GripperYaw(s.eef_quat);
    Track(yaw, hand_yaw, s.eef);
    const Vec3 handle = Add(nut, {kGraspX * std::cos(yaw), kGraspX * std::sin(yaw), 0});
    const double grasp_z = nut[2] + 0.006;  // tcp height: pad tips 5 mm above the table
    const double table = TaskInfo().table_top, peg_top = table + kPegHeight;
    const Vec3 hold = Sub(s.eef, nut);  // the hand's offset from the nut centre while carrying
    // the fingers closed on nothing or the nut hangs away from the hand: grasp again
    const bool lost = s.opening < 0.08 || hold[2] > 0.06 || DistXY(s.eef, nut) > kGraspX + 0.04;
    KeepDown(s.eef_quat, 4.0, &in);
    in.action[6] = 1;
    switch (phase_) {
      case 0: {  // approach above the handle, fingers across it, via the lateral offset while far
        if (!grasp_chosen_) ChooseGrasp(yaw, hand_yaw, Azimuth(handle));
        const double far = DistXY(s.eef, handle);
        Vec3 target = Add(handle, {0, 0, traits().hover});
        if (far > 0.06) target = Add(target, traits().approach);
        MoveTo(s.eef, target, 15.0, &in);
        Turn(GraspTurn(), 2.0, &in);
        in.action[6] = -1;
        if (far < 0.012 && std::abs(s.eef[2] - target[2]) < 0.03) phase_ = 1;
        break;
      }
      case 1: {  // descend; a misjudged target is noticed and corrected close to the handle
        const bool close = s.eef[2] - grasp_z < 0.03;
        Vec3 target = close ? handle : Add(handle, traits().misjudge);
        target[2] = grasp_z;
        MoveTo(s.eef, target, 12.0, &in);
        Turn(GraspTurn(), 2.0, &in);
        in.action[6] = -1;
        in.fine = true;
        const bool early = early_close_ && DistXY(s.eef, handle) < 0.01 && s.eef[2] - grasp_z < 0.035;
        if (early || (Dist(s.eef, Vec3{handle[0], handle[1], grasp_z}) < 0.01 && std::abs(GraspTurn()) < 0.12))
          phase_ = 2, timer_ = 0, early_close_ = false;
        break;
      }
      case 2:  // close; fingers that met each other missed the handle
        in.fine = true;
        if (++timer_ >= 6) {
          if (s.opening < 0.08) {
            Regrasp();
          } else {
            phase_ = 3;
          }
        }
        break;
      case 3: {  // lift the nut bottom clear of the peg tops
        Vec3 target = s.eef;
        target[2] = peg_top + clearance_ + kNutHalfHeight + hold[2];
        MoveTo(s.eef, target, 15.0, &in);
        if (lost) {
          Regrasp();  // the handle slipped
        } else if (s.eef[2] > target[2] - 0.015) {
          phase_ = 4;
          ChooseCarry(yaw, peg);
        }
        break;
      }
      case 4:    // carry over the peg, turning the handle (aim misjudged by some operators)
      case 5: {  // then line the hole up precisely
        const double turn = nut_goal_ - nut_u_;
        Vec3 target = Add(peg, TurnXY(hold, turn));
        if (phase_ == 4) target = Add(target, traits().misjudge);
        target[2] = peg_top + clearance_ + kNutHalfHeight + hold[2];
        MoveTo(s.eef, target, phase_ == 4 ? 15.0 : 20.0, &in);
        Turn(turn, 2.0, &in);
        in.fine = phase_ == 5;
        if (lost) {
          Regrasp();  // dropped on the way
        } else if (phase_ == 4 && DistXY(s.eef, target) < 0.012 && std::abs(turn) < 0.1) {
          phase_ = 5;
        } else if (phase_ == 5 && DistXY(nut, peg) < 0.007) {
          phase_ = 6;
        }
        break;
      }
      case 6: {  // lower around the peg, correcting the alignment; hold while it is off
        const double err = DistXY(nut, peg);
        const bool near_top = nut[2] - kNutHalfHeight < peg_top + 0.015;
        Vec3 target = Add(peg, hold);
        target[2] = (near_top && err > 0.01 ? s.eef[2] : table + 0.02 + hold[2]);
        MoveTo(s.eef, target, 15.0, &in);
        Turn(nut_goal_ - nut_u_, 2.0, &in);
        in.fine = true;
        if (lost) {
          Regrasp();
        } else if (err > 0.02 && near_top) {
          phase_ = 5;  // caught on the peg top: back up and line up again
        } else if (nut[2] < table + 0.045) {
          phase_ = 7, timer_ = 0;
        }
        break;
      }
      default: {  // let go and back off upwards; a nut that did not go down is picked up again
        in.action[6] = -1;
        if (++timer_ > 3) MoveTo(s.eef, {s.eef[0], s.eef[1], peg_top + 0.05}, 10.0, &in);
        if (timer_ > 30) Regrasp();
        break;
      }
    }
    return in;
  }

 private:
  // Unwrapped yaws of the nut and the gripper, followed from step to step.
  void Track(double nut_yaw, double hand_yaw, const Vec3& eef) {
    if (!tracking_) {
      nut_u_ = nut_yaw, hand_u_ = hand_u0_ = hand_yaw, az0_ = Azimuth(eef);
      tracking_ = true;
    } else {
      nut_u_ += WrapAngle(nut_yaw - nut_last_);
      hand_u_ += WrapAngle(hand_yaw - hand_last_);
    }
    nut_last_ = nut_yaw, hand_last_ = hand_yaw;
  }
  // The wrist angle once the arm has swung to azimuth `az`, as far as the operator can tell.
  double Wrist(double az) const { return kWristStart + (az - az0_) - (hand_u_ - hand_u0_); }
  // Of the gripper turns that do the job, the shortest that keeps the wrist off its stops.
  double PickTurn(const std::vector<double>& turns, double az) const {
    double best = turns[0], best_size = 1e9;
    for (double t : turns) {
      const double w = std::abs(Wrist(az) - t);
      const double size = w < kWristSafe ? std::abs(t) : 10 + w;
      if (size < best_size) best = t, best_size = size;
    }
    return best;
  }
  void Regrasp() { phase_ = 0, grasp_chosen_ = false; }
  // The fingers lie across the handle with the gripper at nut yaw + pi/2, modulo a half turn.
  void ChooseGrasp(double nut_yaw, double hand_yaw, double az) {
    const double t = WrapAngle(nut_yaw + kPi / 2 - hand_yaw);
    const double turn = PickTurn({t, t - kPi, t + kPi}, az);
    grasp_offset_ = kPi * std::round((hand_u_ + turn - nut_u_ - kPi / 2) / kPi);
    grasp_chosen_ = true;
  }
  double GraspTurn() const { return nut_u_ + kPi / 2 + grasp_offset_ - hand_u_; }
  // The nut's heading for the carry: with the handle pointing away from the robot the hand
  // would have to reach past the peg, beyond the arm's reach, so such a handle is turned back
  // (to the nearer side) until it points at least this operator's margin towards the base.
  void ChooseCarry(double nut_yaw, const Vec3& peg) {
    const double h = WrapAngle(nut_yaw - Azimuth(peg)), edge = std::acos(max_cos_);
    double turn = 0;
    if (std::cos(h) > max_cos_) turn = PickTurn({edge - h, -edge - h}, Azimuth(peg));
    nut_goal_ = nut_u_ + turn;
  }
  // Gripper yaw command for a remaining turn (radians about world z).
  static void Turn(double turn, double gain, Intent* in) { in->action[5] = std::clamp(gain * turn, -1.0, 1.0); }
  // v turned about world z by `a` (the hand's offset from the nut turns with the gripper).
  static Vec3 TurnXY(const Vec3& v, double a) {
    return {v[0] * std::cos(a) - v[1] * std::sin(a), v[0] * std::sin(a) + v[1] * std::cos(a), v[2]};
  }

  int phase_ = 0, timer_ = 0;
  double clearance_ = 0.04, max_cos_ = -0.5;
  bool tracking_ = false, grasp_chosen_ = false, early_close_ = false;
  double nut_u_ = 0, hand_u_ = 0, hand_u0_ = 0, az0_ = 0, nut_last_ = 0, hand_last_ = 0;
  double grasp_offset_ = 0, nut_goal_ = 0;
};

std::unique_ptr<Expert> MakeNutExpert() { return std::unique_ptr<Expert>(new NutExpert()); }

}  // namespace

TaskEntry NutAssemblyRoundEntry() {
  return {"NutAssemblyRound", "pick up the round nut by its handle and drop it onto the round peg",
          [] { return std::unique_ptr<Task>(new NutTask(kRound)); }, MakeNutExpert};
}

TaskEntry NutAssemblySquareEntry() {
  return {"NutAssemblySquare", "pick up the square nut by its handle and drop it onto the square peg",
          [] { return std::unique_ptr<Task>(new NutTask(kSquare)); }, MakeNutExpert};
}

}  // namespace plex::envs::panda
