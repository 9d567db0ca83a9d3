// C++ core without Python or ROS: a floor grid with a box on it, and two walls for the lines.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "rats_perception/detection.h"
#include "rats_perception/line_fit.h"

using namespace rats_perception;

namespace
{

struct Float6
{
  std::vector<float> data;
  void add(float x, float y, float z, float r, float g, float b) { data.insert(data.end(), { x, y, z, r, g, b }); }
  CloudView view() const
  {
    CloudView v;
    v.data = reinterpret_cast<const std::uint8_t*>(data.data());
    v.rows = data.size() / 6;
    v.cols = 1;
    v.row_stride = 6 * sizeof(float);
    v.col_stride = 0;
    v.packed_rgb = false;
    return v;
  }
};

// A grey floor at z = -1 (the sensor, at the origin, is 1 m above it) with a pink box on it.
Float6 scene(double cx, double cy, double yaw)
{
  Float6 c;
  const float floor_z = -1.0f;
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < 200; ++j)
      c.add(-0.5f + 0.005f * i, -0.5f + 0.005f * j, floor_z, 120, 120, 120);
  const double l = 0.06, w = 0.018, h = 0.012, ca = std::cos(yaw), sa = std::sin(yaw);
  for (int i = 0; i <= 60; ++i)
    for (int j = 0; j <= 18; ++j)
    {
      const double u = -l / 2 + l * i / 60.0, v = -w / 2 + w * j / 18.0;
      c.add(static_cast<float>(cx + ca * u - sa * v), static_cast<float>(cy + sa * u + ca * v),
            static_cast<float>(floor_z + h), 255, 20, 147);  // deep pink
    }
  return c;
}

DetectParams pink()
{
  DetectParams p;
  p.hsv.h_min = 300;
  p.hsv.h_max = 350;
  p.hsv.s_min = 0.5f;
  p.hsv.v_min = 0.3f;
  return p;
}

}  // namespace

TEST(Hsv, MatchesPclConvention)
{
  float h, s, v;
  rgbToHsv(255, 0, 0, h, s, v);
  EXPECT_NEAR(h, 0, 1e-4);
  EXPECT_NEAR(s, 1, 1e-6);
  rgbToHsv(0, 0, 255, h, s, v);
  EXPECT_NEAR(h, 240, 1e-4);
  rgbToHsv(255, 20, 147, h, s, v);
  EXPECT_NEAR(h, 327.6, 0.1);
  HsvRange wrap;
  wrap.h_min = 340;
  wrap.h_max = 20;
  EXPECT_TRUE(wrap.contains(5, 0.5f, 0.5f));
  EXPECT_TRUE(wrap.contains(350, 0.5f, 0.5f));
  EXPECT_FALSE(wrap.contains(180, 0.5f, 0.5f));
}

TEST(Detection, FindsBoxOnFloor)
{
  const Float6 c = scene(0.1, -0.05, 0.4);
  const DetectResult r = detectObjects(c.view(), pink());
  ASSERT_TRUE(r.plane.valid);
  EXPECT_NEAR(r.plane.normal[2], 1.0, 1e-6);
  ASSERT_EQ(r.detections.size(), 1u);
  const Detection& d = r.detections[0];
  EXPECT_NEAR(d.center[0], 0.1, 1e-3);
  EXPECT_NEAR(d.center[1], -0.05, 1e-3);
  EXPECT_NEAR(d.center[2], -1.0 + 0.006, 1e-3);
  EXPECT_NEAR(d.extent[0], 0.06, 2e-3);
  EXPECT_NEAR(d.extent[1], 0.018, 2e-3);
  const double yaw = std::atan2(d.rotation[3], d.rotation[0]);
  double e = std::fmod(yaw - 0.4 + 10 * M_PI + M_PI / 2, M_PI) - M_PI / 2;
  EXPECT_LT(std::fabs(e), 0.02);
}

TEST(Detection, AllNanGivesNothing)
{
  Float6 c;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 1000; ++i)
    c.add(nan, nan, nan, 255, 20, 147);
  const DetectResult r = detectObjects(c.view(), pink());
  EXPECT_TRUE(r.detections.empty());
  EXPECT_EQ(r.num_valid, 0u);
}

TEST(Detection, BadParametersThrow)
{
  const Float6 c = scene(0, 0, 0);
  DetectParams p = pink();
  p.cluster_tolerance = -1;
  EXPECT_THROW(detectObjects(c.view(), p), std::invalid_argument);
  p = pink();
  p.hsv.s_max = 2;
  EXPECT_THROW(detectObjects(c.view(), p), std::invalid_argument);
}

TEST(Lines, TwoWalls)
{
  std::vector<double> xy;
  for (int i = 0; i < 300; ++i)
    xy.insert(xy.end(), { 0.01 * i + 0.2, 0.0 });  // y = 0
  for (int i = 0; i < 200; ++i)
    xy.insert(xy.end(), { 0.0, 0.01 * i + 0.2 });  // x = 0
  LineFitParams p;
  p.threshold = 0.01;
  p.max_lines = 2;
  const std::vector<Line2D> lines = fitLines2D(xy.data(), xy.size() / 2, p);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].num_inliers, 300);
  EXPECT_NEAR(std::fabs(lines[0].angle), M_PI / 2, 1e-6);
  EXPECT_NEAR(lines[0].distance, 0.0, 1e-6);
  EXPECT_THROW(fitLines2D(xy.data(), 2, LineFitParams{ -1.0, 2, 10, 100 }), std::invalid_argument);
}

TEST(Hsv, FilterAgreesWithContainsOnEveryColour)
{
  // HsvFilter's shortcut (no division for colours clearly below s_min or v_min) must not change a
  // single answer: every 8-bit colour against a range whose limits fall exactly on 8-bit colours
  // (s = 0.5 at (200, 100, 100), v = 100 / 255); every third one against a wrapping range, a
  // saturated-only and the full range.
  std::vector<HsvRange> ranges(4);
  ranges[0].h_min = 300;
  ranges[0].h_max = 350;
  ranges[0].s_min = 0.5f;
  ranges[0].v_min = 100.0f / 255.0f;
  ranges[1].h_min = 340;
  ranges[1].h_max = 20;
  ranges[1].s_min = 0.45f;
  ranges[1].v_min = 0.55f;
  ranges[1].s_max = 0.9f;
  ranges[1].v_max = 0.95f;
  ranges[2].s_min = 1.0f;  // only fully saturated colours
  ranges[2].v_min = 1.0f;
  // ranges[3]: everything
  for (const HsvRange& range : ranges)
  {
    const HsvFilter filter(range);
    const int step = &range == &ranges[0] ? 1 : 3;
    long mismatches = 0, inside = 0;
    for (int r = 0; r < 256; r += step)
      for (int g = 0; g < 256; g += step)
        for (int b = 0; b < 256; b += step)
        {
          float h, s, v;
          rgbToHsv(r, g, b, h, s, v);
          const bool want = range.contains(h, s, v);
          inside += want;
          mismatches += filter(r, g, b) != want;
        }
    EXPECT_EQ(mismatches, 0) << "range h " << range.h_min << ".." << range.h_max << " s_min " << range.s_min;
    EXPECT_GT(inside, 0);
  }
  // non-finite channels (a float6 cloud may hold anything) take the exact path
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  for (const HsvRange& range : ranges)
  {
    const HsvFilter filter(range);
    for (float x : { nan, inf, -inf, 0.0f, 255.0f })
      for (float y : { nan, 0.0f, 128.0f, 255.0f })
      {
        float h, s, v;
        rgbToHsv(x, y, 20.0f, h, s, v);
        EXPECT_EQ(filter(x, y, 20.0f), range.contains(h, s, v)) << x << " " << y;
        rgbToHsv(y, 20.0f, x, h, s, v);
        EXPECT_EQ(filter(y, 20.0f, x), range.contains(h, s, v)) << y << " " << x;
      }
  }
}

namespace
{

bool sameDetection(const Detection& a, const Detection& b)
{
  return a.center == b.center && a.rotation == b.rotation && a.extent == b.extent && a.top_center == b.top_center &&
         a.num_points == b.num_points && a.num_top_points == b.num_top_points && a.obb_center == b.obb_center &&
         a.obb_rotation == b.obb_rotation && a.obb_extent == b.obb_extent;
}

// the scene of scene() plus a pink slab (0.3 x 0.2 m, 4 cm high) of the object's colour
Float6 sceneWithSlab(double cx, double cy, double yaw)
{
  Float6 c = scene(cx, cy, yaw);
  for (int i = 0; i <= 100; ++i)
    for (int j = 0; j <= 66; ++j)
      c.add(-0.45f + 0.003f * i, 0.1f + 0.003f * j, -0.96f, 250, 30, 150);
  return c;
}

}  // namespace

TEST(Detection, LargeClusterRejectedBeforeDescribing)
{
  const Float6 c = sceneWithSlab(0.1, -0.05, 0.4);
  const DetectResult all = detectObjects(c.view(), pink());
  ASSERT_EQ(all.detections.size(), 2u);  // the slab (6767 points) first, then the box
  EXPECT_NEAR(all.detections[0].extent[0], 0.3, 0.01);
  EXPECT_EQ(all.num_rejected, 0u);
  // the box's match bounds (l, w within 30 % + 1.2 cm) allow a diagonal of at most ~0.1 m
  DetectParams p = pink();
  p.max_footprint = std::hypot(0.06 * 1.3 + 0.012, 0.018 * 1.3 + 0.012);
  const DetectResult some = detectObjects(c.view(), p);
  EXPECT_EQ(some.num_rejected, 1u);
  ASSERT_EQ(some.detections.size(), 1u);
  EXPECT_TRUE(sameDetection(some.detections[0], all.detections[1]));  // the box, bit for bit
  // a limit just above the box's own diagonal keeps it; one below may drop it, never the reverse
  const double diag = std::hypot(all.detections[1].extent[0], all.detections[1].extent[1]);
  p.max_footprint = diag * 1.01;
  const DetectResult kept = detectObjects(c.view(), p);
  ASSERT_EQ(kept.detections.size(), 1u);
  EXPECT_TRUE(sameDetection(kept.detections[0], all.detections[1]));
  p.max_footprint = -1;
  EXPECT_THROW(detectObjects(c.view(), p), std::invalid_argument);
}

TEST(Detection, RejectionNeverDropsAClusterThatFits)
{
  // soundness over random clusters with outliers: a cluster is rejected only if its described
  // footprint diagonal exceeds the limit (the bound in detection.cpp footprintExceeds)
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int rejected = 0, kept = 0;
  for (int trial = 0; trial < 60; ++trial)
  {
    Float6 c;
    for (int i = 0; i < 100; ++i)
      for (int j = 0; j < 100; ++j)
        c.add(-0.5f + 0.01f * i, -0.5f + 0.01f * j, -1.0f, 120, 120, 120);
    // a pink strip of random size and yaw, some points of it flung out along a chain
    const double l = 0.03 + 0.3 * u(rng), w = 0.01 + 0.1 * u(rng), yaw = 3.0 * u(rng);
    const double ca = std::cos(yaw), sa = std::sin(yaw);
    const int n = 400 + static_cast<int>(1600 * u(rng));
    for (int i = 0; i < n; ++i)
    {
      double a = (u(rng) - 0.5) * l, b = (u(rng) - 0.5) * w;
      if (i % 17 == 0)
        a = l / 2 + 0.005 * (i % 5);  // a short tail beyond the end
      c.add(static_cast<float>(ca * a - sa * b), static_cast<float>(sa * a + ca * b), -0.98f, 255, 20, 147);
    }
    DetectParams p = pink();
    p.cluster_tolerance = 0.03;  // one cluster however sparse the strip
    const DetectResult all = detectObjects(c.view(), p);
    ASSERT_EQ(all.detections.size(), 1u) << "trial " << trial;
    const Detection& d = all.detections[0];
    const double diag = std::hypot(d.extent[0], d.extent[1]);
    p.max_footprint = diag * (0.3 + 1.0 * u(rng));  // the bound is loose by ~0.8: both ways occur
    const DetectResult r = detectObjects(c.view(), p);
    if (r.num_rejected > 0)
    {
      ++rejected;
      EXPECT_GT(diag, p.max_footprint) << "trial " << trial;
    }
    else
    {
      ++kept;
      ASSERT_EQ(r.detections.size(), all.detections.size());
      EXPECT_TRUE(sameDetection(r.detections[0], d));
    }
  }
  EXPECT_GT(rejected, 5);  // the test exercised both ways
  EXPECT_GT(kept, 5);
}
