// GoogleTest for the ROS-free C++ core: FK against KDL's own chain solver, IK round trips over
// random joint vectors, special poses, degenerate targets, linear paths and the path graph.
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <kdl/chainfksolverpos_recursive.hpp>

#include "rats_ik/youbot_kinematics.h"

using namespace rats_ik;

namespace
{
JointVector randomQ(const ArmParams& p, std::mt19937& rng)
{
  JointVector q;
  for (int i = 0; i < kNumJoints; ++i)
    q[i] = std::uniform_real_distribution<double>(p.lower[i], p.upper[i])(rng);
  return q;
}

double poseError(const KDL::Frame& a, const KDL::Frame& b, double* rot)
{
  const KDL::Twist d = KDL::diff(a, b);
  *rot = d.rot.Norm();
  return d.vel.Norm();
}

double jointError(const JointVector& a, const JointVector& b)
{
  double e = 0.0;
  for (int i = 0; i < kNumJoints; ++i)
    e = std::max(e, std::fabs(a[i] - b[i]));
  return e;
}
}  // namespace

TEST(Fk, CandleIsStraightUp)
{
  YoubotKinematics k;
  const KDL::Frame f = k.fk(k.params().candle);
  EXPECT_NEAR(f.p.x(), 0.033, 1e-12);
  EXPECT_NEAR(f.p.y(), 0.0, 1e-12);
  EXPECT_NEAR(f.p.z(), 0.655, 1e-12);
  double rot;
  poseError(f, KDL::Frame(KDL::Vector(0.033, 0, 0.655)), &rot);
  EXPECT_LT(rot, 1e-12);
}

TEST(Fk, MatchesKdlChain)
{
  YoubotKinematics k;
  const KDL::Chain chain = k.chain();
  ASSERT_EQ(chain.getNrOfJoints(), 5u);
  KDL::ChainFkSolverPos_recursive solver(chain);
  std::mt19937 rng(1);
  for (int n = 0; n < 1000; ++n)
  {
    const JointVector q = randomQ(k.params(), rng);
    KDL::JntArray j(5);
    for (int i = 0; i < 5; ++i)
      j(i) = q[i];
    KDL::Frame ref;
    ASSERT_GE(solver.JntToCart(j, ref), 0);
    double rot;
    EXPECT_LT(poseError(k.fk(q), ref, &rot), 1e-12);
    EXPECT_LT(rot, 1e-12);
  }
}

TEST(Ik, RoundTripRandom)
{
  YoubotKinematics k;
  std::mt19937 rng(2);
  for (int n = 0; n < 20000; ++n)
  {
    const JointVector q = randomQ(k.params(), rng);
    const KDL::Frame target = k.fk(q);
    std::array<IkSolution, kNumConfigs> sols;
    k.ikAll(target, &sols);
    bool found = false;
    for (const auto& s : sols)
    {
      if (s.status != Status::Ok)
        continue;
      EXPECT_TRUE(k.withinLimits(s.q));
      double rot;
      EXPECT_LT(poseError(k.fk(s.q), target, &rot), 1e-9);
      EXPECT_LT(rot, 1e-9);
      found = found || jointError(s.q, q) < 1e-6;
    }
    ASSERT_TRUE(found) << "sample " << n;
    // and the branch label of q is the branch that reproduces it
    JointVector back;
    ASSERT_EQ(k.ik(target, k.configOf(q), &back), Status::Ok);
    EXPECT_LT(jointError(back, q), 1e-6);
  }
}

TEST(Ik, StretchedArmIsNotClamped)
{
  YoubotKinematics k;
  JointVector q = k.params().candle;
  q[1] += 0.7;  // lean forward, arm straight (theta3 = 0), wrist straight
  for (double t3 : { 0.0, 1e-8, 1e-5, 1e-3 })
  {
    JointVector qq = q;
    qq[2] = k.params().candle[2] + t3;
    const KDL::Frame target = k.fk(qq);
    JointVector sol;
    ASSERT_EQ(k.ik(target, Config::FrontElbowUp, &sol), Status::Ok);
    double rot;
    EXPECT_LT(poseError(k.fk(sol), target, &rot), 1e-9) << t3;
  }
}

TEST(Ik, OutOfReachAndOrientation)
{
  YoubotKinematics k;
  JointVector q;
  EXPECT_EQ(k.ik(KDL::Frame(KDL::Vector(1.0, 0.0, 0.2)), Config::FrontElbowUp, &q), Status::OutOfReach);
  // approach along +y at a point on the x axis: normal to the only arm plane
  const KDL::Frame sideways(KDL::Rotation::RotX(-M_PI / 2), KDL::Vector(0.25, 0.0, 0.1));
  EXPECT_EQ(k.ik(sideways, Config::FrontElbowUp, &q), Status::UnreachableOrientation);
}

TEST(Ik, OnAxisKeepsCurrentJ1)
{
  YoubotKinematics k;
  // tool point on the j1 axis, approach straight up: j1 is free, so the current j1 is kept
  JointVector q_cur = k.params().candle;
  q_cur[0] = 1.5;
  const KDL::Frame target(KDL::Vector(0.0, 0.0, 0.5));  // approach up, point on the axis
  std::array<IkSolution, kNumConfigs> sols;
  k.ikAll(target, &sols, &q_cur);
  int ok = 0;
  for (int c = 0; c < 2; ++c)
    if (sols[c].status == Status::Ok)
    {
      ++ok;
      EXPECT_NEAR(sols[c].q[0], 1.5, 1e-12);
      double rot;
      EXPECT_LT(poseError(k.fk(sols[c].q), target, &rot), 1e-9);
      EXPECT_LT(rot, 1e-9);
    }
  EXPECT_GT(ok, 0);
}

TEST(Path, LinearApproachFourCentimetres)
{
  const KDL::Frame a(KDL::Rotation::RotY(M_PI), KDL::Vector(0.25, 0.05, 0.10));
  const KDL::Frame b(KDL::Rotation::RotY(M_PI), KDL::Vector(0.25, 0.05, 0.06));
  const auto path = linearPath(a, b, 0.005);
  ASSERT_EQ(path.size(), 8u);
  KDL::Vector prev = a.p;
  for (const auto& f : path)
  {
    EXPECT_NEAR((f.p - prev).Norm(), 0.005, 1e-12);
    prev = f.p;
  }
  EXPECT_TRUE(KDL::Equal(path.back(), b, 1e-15));
}

TEST(Path, PlanKeepsConfiguration)
{
  YoubotKinematics k;
  std::vector<KDL::Frame> poses;
  for (int i = 0; i < 10; ++i)
    poses.emplace_back(KDL::Rotation::RotY(M_PI), KDL::Vector(0.15 + 0.01 * i, 0.05, 0.05));
  JointVector start;
  ASSERT_EQ(k.ik(poses[0], Config::FrontElbowUp, &start), Status::Ok);
  const PlanResult r = plan(k, start, poses);
  ASSERT_TRUE(r.ok) << r.failed_index << " " << statusName(r.failed_status);
  for (Config c : r.configs)
    EXPECT_EQ(c, Config::FrontElbowUp);
  poses.emplace_back(KDL::Vector(2.0, 0.0, 0.0));
  const PlanResult bad = plan(k, start, poses);
  EXPECT_FALSE(bad.ok);
  EXPECT_EQ(bad.failed_index, 10);
  EXPECT_EQ(bad.failed_status, Status::OutOfReach);
}
