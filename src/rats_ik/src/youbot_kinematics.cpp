// Closed-form youBot arm kinematics (SPEC §6, thesis 5.5). See youbot_kinematics.h.
#include "rats_ik/youbot_kinematics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <kdl/joint.hpp>
#include <kdl/path_line.hpp>
#include <kdl/rotational_interpolation_sa.hpp>
#include <kdl/segment.hpp>

namespace rats_ik
{
namespace
{
constexpr double kTwoPi = 2.0 * M_PI;
// A target closer than this to the j1 axis is "on the axis" (m); its plane comes from the approach.
constexpr double kAxisEps = 1e-9;
// A direction shorter than this after removing its out-of-plane part has no usable in-plane part.
constexpr double kDirEps = 1e-9;
// |cos theta3| beyond 1 by at most this is rounding, clamped; anything more is out of reach.
constexpr double kCosRoundoff = 1e-12;

bool finite(double v) { return std::isfinite(v); }
}  // namespace

void ArmParams::validate() const
{
  std::ostringstream err;
  const double lengths[] = { a2, a3, d5 + tool_z };
  const char* names[] = { "a2", "a3", "d5 + tool_z" };
  for (int i = 0; i < 3; ++i)
    if (!finite(lengths[i]) || lengths[i] <= 0.0)
      err << names[i] << " must be a positive length in metres (got " << lengths[i] << "); ";
  if (!finite(base_z) || !finite(j2_x) || !finite(j2_z))
    err << "base_z, j2_x and j2_z must be finite; ";
  for (int i = 0; i < kNumJoints; ++i)
  {
    if (!finite(candle[i]) || !finite(lower[i]) || !finite(upper[i]))
      err << "joint " << i + 1 << ": candle and limits must be finite; ";
    else if (!(lower[i] < upper[i]))
      err << "joint " << i + 1 << ": lower limit " << lower[i] << " is not below upper limit " << upper[i] << "; ";
    if (sign[i] != 1.0 && sign[i] != -1.0)
      err << "joint " << i + 1 << ": sign must be +1 or -1 (got " << sign[i] << "); ";
  }
  if (!finite(limit_tolerance) || limit_tolerance < 0.0 || limit_tolerance > 1e-3)
    err << "limit_tolerance must be in [0, 1e-3] rad; ";
  const std::string msg = err.str();
  if (!msg.empty())
    throw std::invalid_argument("invalid arm parameters: " + msg.substr(0, msg.size() - 2));
}

const char* configName(Config c)
{
  switch (c)
  {
    case Config::FrontElbowUp:
      return "front_elbow_up";
    case Config::FrontElbowDown:
      return "front_elbow_down";
    case Config::BackElbowUp:
      return "back_elbow_up";
    case Config::BackElbowDown:
      return "back_elbow_down";
  }
  return "unknown";
}

const char* statusName(Status s)
{
  switch (s)
  {
    case Status::Ok:
      return "ok";
    case Status::OutOfReach:
      return "out_of_reach";
    case Status::JointLimits:
      return "joint_limits";
    case Status::UnreachableOrientation:
      return "unreachable_orientation";
  }
  return "unknown";
}

const char* statusMessage(Status s)
{
  switch (s)
  {
    case Status::Ok:
      return "ok";
    case Status::OutOfReach:
      return "out of reach: the wrist point is farther from j2 than a2 + a3 (or nearer than |a2 - a3|)";
    case Status::JointLimits:
      return "outside the joint limits";
    case Status::UnreachableOrientation:
      return "unreachable orientation: the approach axis is normal to the arm plane";
  }
  return "unknown";
}

YoubotKinematics::YoubotKinematics(const ArmParams& params) : params_(params)
{
  params_.validate();
  l45_ = params_.d5 + params_.tool_z;
}

JointVector YoubotKinematics::toCandleZero(const JointVector& q) const
{
  JointVector t;
  for (int i = 0; i < kNumJoints; ++i)
    t[i] = params_.sign[i] * (q[i] - params_.candle[i]);
  return t;
}

JointVector YoubotKinematics::fromCandleZero(const JointVector& theta) const
{
  JointVector q;
  for (int i = 0; i < kNumJoints; ++i)
    q[i] = params_.candle[i] + params_.sign[i] * theta[i];
  return q;
}

bool YoubotKinematics::withinLimits(const JointVector& q, double tolerance) const
{
  for (int i = 0; i < kNumJoints; ++i)
    if (!(q[i] >= params_.lower[i] - tolerance && q[i] <= params_.upper[i] + tolerance))
      return false;
  return true;
}

KDL::Frame YoubotKinematics::fk(const JointVector& q) const
{
  const JointVector t = toCandleZero(q);
  const double t23 = t[1] + t[2];
  const double alpha = t23 + t[3];
  const double r = params_.j2_x + params_.a2 * std::sin(t[1]) + params_.a3 * std::sin(t23) + l45_ * std::sin(alpha);
  const double z =
      params_.base_z + params_.j2_z + params_.a2 * std::cos(t[1]) + params_.a3 * std::cos(t23) + l45_ * std::cos(alpha);
  const double c1 = std::cos(t[0]), s1 = std::sin(t[0]);
  return KDL::Frame(KDL::Rotation::RotZ(t[0]) * KDL::Rotation::RotY(alpha) * KDL::Rotation::RotZ(t[4]),
                    KDL::Vector(c1 * r, s1 * r, z));
}

double YoubotKinematics::planeAngle(const KDL::Frame& target, const JointVector* q_current) const
{
  const KDL::Vector& p = target.p;
  if (std::hypot(p.x(), p.y()) > kAxisEps)
    return std::atan2(p.y(), p.x());
  // On the j1 axis every vertical plane holds the point: the approach axis picks the plane ...
  const KDL::Vector a = target.M.UnitZ();
  if (std::hypot(a.x(), a.y()) > kDirEps)
    return std::atan2(a.y(), a.x());
  // ... and with a vertical approach too, keep the current j1 (SPEC §6).
  if (q_current)
    return params_.sign[0] * ((*q_current)[0] - params_.candle[0]);
  return 0.0;
}

Status YoubotKinematics::project(const KDL::Frame& target, KDL::Frame* projected, const JointVector* q_current) const
{
  return projectOnto(target, planeAngle(target, q_current), projected);
}

Status YoubotKinematics::projectOnto(const KDL::Frame& target, double psi, KDL::Frame* projected) const
{
  const KDL::Vector n(-std::sin(psi), std::cos(psi), 0.0);  // normal of the arm plane
  const KDL::Vector a = target.M.UnitZ();
  const double an = KDL::dot(a, n);
  KDL::Vector ap = a - an * n;
  const double norm = ap.Norm();
  if (norm < kDirEps)
    return Status::UnreachableOrientation;
  *projected = target;
  if (std::fabs(an) > 1e-15)
  {
    ap = ap / norm;
    // Rodrigues: rotate about k = a x a_p (normal to a and n) by the angle between a and a_p.
    KDL::Vector k = a * ap;
    const double sin_angle = k.Norm();
    const double angle = std::atan2(sin_angle, KDL::dot(a, ap));
    k = k / sin_angle;
    projected->M = KDL::Rotation::Rot2(k, angle) * target.M;
  }
  return Status::Ok;
}

bool YoubotKinematics::toDriver(const double theta[kNumJoints], JointVector* q) const
{
  const double tol = params_.limit_tolerance;
  for (int i = 0; i < kNumJoints; ++i)
  {
    double v = params_.candle[i] + params_.sign[i] * theta[i];
    const double lo = params_.lower[i] - tol;
    v += kTwoPi * std::ceil((lo - v) / kTwoPi);  // lowest representation >= lo
    if (v > params_.upper[i] + tol)
      return false;
    (*q)[i] = std::min(std::max(v, params_.lower[i]), params_.upper[i]);
  }
  return true;
}

Status YoubotKinematics::solveBranch(const KDL::Frame& target, double theta1, bool back, IkSolution* up,
                                     IkSolution* down) const
{
  // target is already projected onto the plane of theta1. Express it in the j1 frame.
  const double c1 = std::cos(theta1), s1 = std::sin(theta1);
  const double px = c1 * target.p.x() + s1 * target.p.y();
  const double pz = target.p.z() - params_.base_z;
  const KDL::Rotation r1 = KDL::Rotation::RotZ(-theta1) * target.M;
  const KDL::Vector a1 = r1.UnitZ();
  const double alpha = std::atan2(a1.x(), a1.z());           // pitch theta2 + theta3 + theta4
  const KDL::Rotation m = KDL::Rotation::RotY(-alpha) * r1;  // = RotZ(theta5)
  const double theta5 = std::atan2(m(1, 0), m(0, 0));

  // Wrist point (j4 axis) relative to j2, then the law of cosines for theta3.
  const double wx = px - l45_ * std::sin(alpha) - params_.j2_x;
  const double wz = pz - l45_ * std::cos(alpha) - params_.j2_z;
  const double a2 = params_.a2, a3 = params_.a3;
  double c3 = (wx * wx + wz * wz - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
  if (c3 > 1.0 || c3 < -1.0)
  {
    if (std::fabs(c3) - 1.0 > kCosRoundoff)
    {
      up->status = down->status = Status::OutOfReach;
      return Status::OutOfReach;
    }
    c3 = c3 > 0.0 ? 1.0 : -1.0;  // only what rounding pushed outside [-1, 1]
  }
  const double s3 = std::sqrt(std::max(0.0, 1.0 - c3 * c3));
  const double phi = std::atan2(wx, wz);
  IkSolution* sols[2] = { up, down };
  for (int e = 0; e < 2; ++e)
  {
    // Front: elbow up is theta3 >= 0 (the forearm tilts further forward than the upper arm);
    // the back branch is the mirror image.
    const double sgn = ((e == 0) != back) ? 1.0 : -1.0;
    const double theta3 = std::atan2(sgn * s3, c3);
    const double theta2 = phi - std::atan2(a3 * std::sin(theta3), a2 + a3 * std::cos(theta3));
    const double theta4 = alpha - theta2 - theta3;
    const double theta[kNumJoints] = { theta1, theta2, theta3, theta4, theta5 };
    sols[e]->status = toDriver(theta, &sols[e]->q) ? Status::Ok : Status::JointLimits;
  }
  return Status::Ok;
}

void YoubotKinematics::ikAll(const KDL::Frame& target, std::array<IkSolution, kNumConfigs>* out,
                             const JointVector* q_current) const
{
  KDL::Frame projected;
  const double psi = planeAngle(target, q_current);
  if (projectOnto(target, psi, &projected) != Status::Ok)
  {
    for (auto& s : *out)
      s.status = Status::UnreachableOrientation;
    return;
  }
  solveBranch(projected, psi, false, &(*out)[0], &(*out)[1]);
  solveBranch(projected, psi + M_PI, true, &(*out)[2], &(*out)[3]);
}

Status YoubotKinematics::ik(const KDL::Frame& target, Config config, JointVector* q, const JointVector* q_current) const
{
  KDL::Frame projected;
  const double psi = planeAngle(target, q_current);
  const Status ps = projectOnto(target, psi, &projected);
  if (ps != Status::Ok)
    return ps;
  const bool back = config == Config::BackElbowUp || config == Config::BackElbowDown;
  const bool elbow_up = config == Config::FrontElbowUp || config == Config::BackElbowUp;
  IkSolution up, down;
  solveBranch(projected, back ? psi + M_PI : psi, back, &up, &down);
  const IkSolution& s = elbow_up ? up : down;
  if (s.status == Status::Ok)
    *q = s.q;
  return s.status;
}

Config YoubotKinematics::configOf(const JointVector& q) const
{
  const JointVector t = toCandleZero(q);
  const KDL::Frame f = fk(q);
  const KDL::Vector u(std::cos(t[0]), std::sin(t[0]), 0.0);
  bool back;
  if (std::hypot(f.p.x(), f.p.y()) > kAxisEps)
    back = KDL::dot(f.p, u) < 0.0;
  else
    back = KDL::dot(f.M.UnitZ(), u) < -kDirEps;
  const bool up = back ? t[2] <= 0.0 : t[2] >= 0.0;
  if (back)
    return up ? Config::BackElbowUp : Config::BackElbowDown;
  return up ? Config::FrontElbowUp : Config::FrontElbowDown;
}

KDL::Chain YoubotKinematics::chain() const
{
  // URDF semantics: child = parent * Trans(xyz) * RPY(rpy) * Rot(axis, q), which is what
  // kdl_parser builds: Segment(Joint(origin.p, origin.M * axis, RotAxis), origin).
  const ArmParams& p = params_;
  const KDL::Vector xyz[kNumJoints] = { KDL::Vector(0, 0, p.base_z), KDL::Vector(p.j2_x, 0, p.j2_z),
                                        KDL::Vector(0, 0, p.a2), KDL::Vector(0, 0, p.a3), KDL::Vector(0, 0, p.d5) };
  KDL::Chain chain;
  for (int i = 0; i < kNumJoints; ++i)
  {
    const bool about_z = i == 0 || i == 4;
    const double offset = -p.sign[i] * p.candle[i];
    const KDL::Rotation rpy = about_z ? KDL::Rotation::RotZ(offset) : KDL::Rotation::RotY(offset);
    const KDL::Vector axis = about_z ? KDL::Vector(0, 0, p.sign[i]) : KDL::Vector(0, p.sign[i], 0);
    const KDL::Frame origin(rpy, xyz[i]);
    const std::string name = "arm_joint_" + std::to_string(i + 1);
    chain.addSegment(KDL::Segment("arm_link_" + std::to_string(i + 1),
                                  KDL::Joint(name, origin.p, origin.M * axis, KDL::Joint::RotAxis), origin));
  }
  chain.addSegment(KDL::Segment("arm_tool_link", KDL::Joint("arm_tool_joint", KDL::Joint::None),
                                KDL::Frame(KDL::Vector(0, 0, p.tool_z))));
  return chain;
}

double jointCost(const JointVector& a, const JointVector& b)
{
  double k = 0.0;
  for (int i = 0; i < kNumJoints; ++i)
    k += (a[i] - b[i]) * (a[i] - b[i]);
  return k;
}

std::vector<KDL::Frame> linearPath(const KDL::Frame& from, const KDL::Frame& to, double step, double angle_step)
{
  if (!(step > 0.0) || !std::isfinite(step) || !(angle_step > 0.0) || !std::isfinite(angle_step))
    throw std::invalid_argument("linear_path: step (m) and angle_step (rad) must be positive and finite");
  // eqradius: one angle_step of rotation counts as one step of path length.
  KDL::Path_Line path(from, to, new KDL::RotationalInterpolation_SingleAxis(), step / angle_step, true);
  const double length = path.PathLength();
  const int n = std::max(1, static_cast<int>(std::ceil(length / step - 1e-9)));
  std::vector<KDL::Frame> out;
  out.reserve(n);
  for (int i = 1; i < n; ++i)
    out.push_back(path.Pos(length * i / n));
  out.push_back(to);
  return out;
}

namespace
{
// The graph plan() searches: one layer per pose, m nodes per layer ((gripper variant,
// configuration): node a * kNumConfigs + c), cost[i][v] the cheapest K from q_start to node v of
// layer i (infinity: no solution there), prev[i][v] its node in layer i - 1.
struct PlanGraph
{
  PlanGraph(std::size_t n, int m)
    : sols(n, std::vector<IkSolution>(m))
    , cost(n, std::vector<double>(m, std::numeric_limits<double>::infinity()))
    , prev(n, std::vector<int>(m, -1))
  {
  }
  std::vector<std::vector<IkSolution>> sols;
  std::vector<std::vector<double>> cost;
  std::vector<std::vector<int>> prev;
};

// Every configuration of pose (and, with alts = 2, of pose * RotZ(pi): the same grasp with the
// fingers swapped), seeded with seed.
void solveLayer(const YoubotKinematics& kin, const KDL::Frame& pose, int alts, const JointVector& seed,
                std::vector<IkSolution>& out)
{
  const KDL::Rotation flip = KDL::Rotation::RotZ(M_PI);
  std::array<IkSolution, kNumConfigs> layer;
  for (int a = 0; a < alts; ++a)
  {
    KDL::Frame target = pose;
    if (a == 1)
      target.M = target.M * flip;
    kin.ikAll(target, &layer, &seed);
    for (int c = 0; c < kNumConfigs; ++c)
      out[a * kNumConfigs + c] = layer[c];
  }
}

// The cheapest way to each solved node of layer i (from q_start for i = 0); the cheapest node of
// the layer, or -1 when none has a solution.
int relaxLayer(PlanGraph& g, std::size_t i, const JointVector& q_start)
{
  const double inf = std::numeric_limits<double>::infinity();
  const int m = static_cast<int>(g.sols[i].size());
  int best = -1;
  for (int v = 0; v < m; ++v)
  {
    if (g.sols[i][v].status != Status::Ok)
      continue;
    if (i == 0)
      g.cost[i][v] = jointCost(q_start, g.sols[i][v].q);
    else
      for (int pv = 0; pv < m; ++pv)
      {
        if (g.cost[i - 1][pv] == inf)
          continue;
        const double k = g.cost[i - 1][pv] + jointCost(g.sols[i - 1][pv].q, g.sols[i][v].q);
        if (k < g.cost[i][v])
        {
          g.cost[i][v] = k;
          g.prev[i][v] = pv;
        }
      }
    if (best < 0 || g.cost[i][v] < g.cost[i][best])
      best = v;
  }
  return best;
}

// Why a layer has no solution: UnreachableOrientation when that is every node's status, else
// JointLimits when that is any node's, else OutOfReach.
Status failureOf(const std::vector<IkSolution>& layer)
{
  Status why = Status::OutOfReach;
  bool all_orientation = true;
  for (const auto& s : layer)
  {
    if (s.status == Status::JointLimits)
      why = Status::JointLimits;
    all_orientation = all_orientation && s.status == Status::UnreachableOrientation;
  }
  return all_orientation ? Status::UnreachableOrientation : why;
}

// The cheapest chain through a fully solved graph, back from its cheapest last node, into res.
void backtrack(const PlanGraph& g, PlanResult& res)
{
  const std::size_t n = g.sols.size();
  const int m = static_cast<int>(g.sols[n - 1].size());
  int v = 0;
  for (int k = 1; k < m; ++k)
    if (g.cost[n - 1][k] < g.cost[n - 1][v])
      v = k;
  res.cost = g.cost[n - 1][v];
  res.q.resize(n);
  res.configs.resize(n);
  res.flipped.resize(n);
  for (size_t i = n; i-- > 0;)
  {
    res.q[i] = g.sols[i][v].q;
    res.configs[i] = static_cast<Config>(v % kNumConfigs);
    res.flipped[i] = v >= kNumConfigs;
    v = g.prev[i][v];
  }
}

}  // namespace

PlanResult plan(const YoubotKinematics& kin, const JointVector& q_start, const std::vector<KDL::Frame>& poses,
                bool symmetric_gripper)
{
  PlanResult res;
  const size_t n = poses.size();
  const int alts = symmetric_gripper ? 2 : 1;
  PlanGraph g(n, kNumConfigs * alts);
  JointVector seed = q_start;
  for (size_t i = 0; i < n; ++i)
  {
    solveLayer(kin, poses[i], alts, seed, g.sols[i]);
    const int best = relaxLayer(g, i, q_start);
    if (best < 0)
    {
      res.failed_index = static_cast<int>(i);
      res.failed_status = failureOf(g.sols[i]);
      return res;
    }
    seed = g.sols[i][best].q;
  }
  res.ok = true;
  if (n > 0)
    backtrack(g, res);
  return res;
}

}  // namespace rats_ik
