// Closed-form kinematics of the KUKA youBot arm (5 revolute joints) on Orocos KDL frames.
//
// ROS-free: this library knows nothing of ROS; the Python module rats_ik._core wraps it.
// Conventions (SPEC §2, §6; config/youbot_arm.yaml):
//   * poses are KDL::Frames of the tool point (centre between the fingertip ends, z = approach,
//     y = finger travel) in the arm base frame arm_link_0;
//   * joint values q are in the youbot_driver convention (fold = 0); the candle-zero angle is
//     theta_i = sign_i * (q_i - candle_i) with sign = (-1, +1, +1, +1, -1) for the youBot;
//   * the chain is  Trans(0,0,base_z) Rz(theta1) Trans(j2_x,0,j2_z) Ry(theta2) Trans(0,0,a2)
//     Ry(theta3) Trans(0,0,a3) Ry(theta4) Trans(0,0,d5) Rz(theta5) Trans(0,0,tool_z).
#ifndef RATS_IK_YOUBOT_KINEMATICS_H
#define RATS_IK_YOUBOT_KINEMATICS_H

#include <array>
#include <string>
#include <vector>

#include <kdl/chain.hpp>
#include <kdl/frames.hpp>

namespace rats_ik
{
constexpr int kNumJoints = 5;
constexpr int kNumConfigs = 4;
using JointVector = std::array<double, kNumJoints>;

/// Geometry and limits of the arm. Defaults = config/youbot_arm.yaml (the driver's limits).
struct ArmParams
{
  double base_z = 0.0;    ///< z of the j1 origin above arm_link_0 (m)
  double j2_x = 0.033;    ///< j1 axis -> j2 axis along x of arm_link_1 (m)
  double j2_z = 0.147;    ///< arm_link_1 -> j2 axis along z (m)
  double a2 = 0.155;      ///< j2 -> j3 (m)
  double a3 = 0.135;      ///< j3 -> j4 (m)
  double d5 = 0.113;      ///< j4 -> j5 frame (m)
  double tool_z = 0.105;  ///< j5 frame -> tool point (m)
  JointVector candle{ { 2.94961, 1.13446, -2.54818, 1.78896, 2.92343 } };  ///< q of the candle pose
  JointVector sign{ { -1.0, 1.0, 1.0, 1.0, -1.0 } };                       ///< theta = sign * (q - candle)
  /// rad; the driver's strict limits from the encoder ticks (it refuses a setpoint on a limit)
  JointVector lower{ { 0.010069207223044208, 0.010069207223044208, -5.026548245743669, 0.022123891926688684,
                       0.11061945963344343 } };
  JointVector upper{ { 5.84014018936564, 2.617993877991494, -0.015707963267948967, 3.4292032486367465,
                       5.641592441305614 } };  ///< rad
  double limit_tolerance = 1e-9;               ///< rad; a solution this close outside a limit is clamped onto it

  /// Throws std::invalid_argument with a message when a value makes no sense.
  void validate() const;
};

/// The four solution branches: front/back (theta1 and theta1 + pi) x elbow up/down (+-theta3).
enum class Config : int
{
  FrontElbowUp = 0,
  FrontElbowDown = 1,
  BackElbowUp = 2,
  BackElbowDown = 3
};

enum class Status : int
{
  Ok = 0,
  OutOfReach = 1,              ///< the wrist point is farther than a2 + a3 (or nearer than |a2 - a3|)
  JointLimits = 2,             ///< a solution exists but a joint would leave its limits
  UnreachableOrientation = 3,  ///< the approach axis is normal to the arm plane
};

const char* configName(Config c);
const char* statusName(Status s);
const char* statusMessage(Status s);

struct IkSolution
{
  Status status = Status::OutOfReach;
  JointVector q{};
};

/// Closed-form forward and inverse kinematics (thesis 5.5 / SPEC §6).
class YoubotKinematics
{
public:
  explicit YoubotKinematics(const ArmParams& params = ArmParams());

  const ArmParams& params() const { return params_; }

  /// Tool pose in arm_link_0 for q (driver convention). No limit check.
  KDL::Frame fk(const JointVector& q) const;

  /// One configuration. target must be a proper rigid transform (the bindings check that).
  /// If the orientation cannot be taken exactly by the 5-DOF arm, it is projected onto the arm
  /// plane (minimal rotation of the approach axis into the plane) and the projected pose is solved.
  /// q_current (may be null) supplies j1 when the target is on the j1 axis with a vertical approach.
  Status ik(const KDL::Frame& target, Config config, JointVector* q, const JointVector* q_current = nullptr) const;

  /// All four configurations at once (shares the common work); out[i] is for Config(i).
  void ikAll(const KDL::Frame& target, std::array<IkSolution, kNumConfigs>* out,
             const JointVector* q_current = nullptr) const;

  /// The pose the arm actually takes for `target` (orientation projected onto the arm plane);
  /// Status::UnreachableOrientation when the approach axis is normal to the plane.
  Status project(const KDL::Frame& target, KDL::Frame* projected, const JointVector* q_current = nullptr) const;

  /// Which branch a joint vector belongs to (as ik/ikAll would label it).
  Config configOf(const JointVector& q) const;

  JointVector toCandleZero(const JointVector& q) const;
  JointVector fromCandleZero(const JointVector& theta) const;
  bool withinLimits(const JointVector& q, double tolerance = 0.0) const;

  /// The same arm as an Orocos KDL chain (URDF semantics, driver-convention joint values), for
  /// KDL's numeric solvers and cross-checks.
  KDL::Chain chain() const;

private:
  // Plane angle psi = theta1 of the front branch (from the position, else the approach, else q_current).
  double planeAngle(const KDL::Frame& target, const JointVector* q_current) const;
  Status projectOnto(const KDL::Frame& target, double psi, KDL::Frame* projected) const;
  Status solveBranch(const KDL::Frame& target, double theta1, bool back, IkSolution* up, IkSolution* down) const;
  bool toDriver(const double theta[kNumJoints], JointVector* q) const;

  ArmParams params_;
  double l45_;  // d5 + tool_z
};

/// Cost between two joint vectors: K = sum (dq_i)^2 (SPEC §6).
double jointCost(const JointVector& a, const JointVector& b);

/// Poses from `from` to `to` every `step` metres along a straight line (KDL Path_Line, single-axis
/// rotational interpolation; a rotation counts `angle_step` rad as one step). Excludes `from`,
/// ends exactly at `to`; at least one pose.
std::vector<KDL::Frame> linearPath(const KDL::Frame& from, const KDL::Frame& to, double step = 0.005,
                                   double angle_step = 0.05);

struct PlanResult
{
  bool ok = false;
  int failed_index = -1;              ///< first pose without any solution (when !ok)
  Status failed_status = Status::Ok;  ///< why (best status over the configurations)
  std::vector<JointVector> q;         ///< one joint vector per pose (when ok)
  std::vector<Config> configs;        ///< the configuration of each
  std::vector<bool> flipped;          ///< solved for pose * RotZ(pi) (symmetric_gripper only)
  double cost = 0.0;                  ///< total K from q_start
};

/// Cheapest chain through the (pose x configuration) graph, edges weighted by K, starting at
/// q_start (dynamic programming = shortest path in the layered graph). With symmetric_gripper,
/// each pose may also be taken turned by pi about the approach axis (a two-finger gripper grasps
/// the same either way), which doubles the nodes per pose.
PlanResult plan(const YoubotKinematics& kin, const JointVector& q_start, const std::vector<KDL::Frame>& poses,
                bool symmetric_gripper = false);

}  // namespace rats_ik

#endif  // RATS_IK_YOUBOT_KINEMATICS_H
