// C++ core without Python or ROS: a floor grid with a box on it, and two walls for the lines.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "rats_perception/detection.h"
#include "rats_perception/line_fit.h"

using namespace rats_perception;

namespace {

struct Float6 {
  std::vector<float> data;
  void add(float x, float y, float z, float r, float g, float b) { data.insert(data.end(), {x, y, z, r, g, b}); }
  CloudView view() const {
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
Float6 scene(double cx, double cy, double yaw) {
  Float6 c;
  const float floor_z = -1.0f;
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < 200; ++j) c.add(-0.5f + 0.005f * i, -0.5f + 0.005f * j, floor_z, 120, 120, 120);
  const double l = 0.06, w = 0.018, h = 0.012, ca = std::cos(yaw), sa = std::sin(yaw);
  for (int i = 0; i <= 60; ++i)
    for (int j = 0; j <= 18; ++j) {
      const double u = -l / 2 + l * i / 60.0, v = -w / 2 + w * j / 18.0;
      c.add(static_cast<float>(cx + ca * u - sa * v), static_cast<float>(cy + sa * u + ca * v),
            static_cast<float>(floor_z + h), 255, 20, 147);  // deep pink
    }
  return c;
}

DetectParams pink() {
  DetectParams p;
  p.hsv.h_min = 300;
  p.hsv.h_max = 350;
  p.hsv.s_min = 0.5f;
  p.hsv.v_min = 0.3f;
  return p;
}

}  // namespace

TEST(Hsv, MatchesPclConvention) {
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

TEST(Detection, FindsBoxOnFloor) {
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

TEST(Detection, AllNanGivesNothing) {
  Float6 c;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 1000; ++i) c.add(nan, nan, nan, 255, 20, 147);
  const DetectResult r = detectObjects(c.view(), pink());
  EXPECT_TRUE(r.detections.empty());
  EXPECT_EQ(r.num_valid, 0u);
}

TEST(Detection, BadParametersThrow) {
  const Float6 c = scene(0, 0, 0);
  DetectParams p = pink();
  p.cluster_tolerance = -1;
  EXPECT_THROW(detectObjects(c.view(), p), std::invalid_argument);
  p = pink();
  p.hsv.s_max = 2;
  EXPECT_THROW(detectObjects(c.view(), p), std::invalid_argument);
}

TEST(Lines, TwoWalls) {
  std::vector<double> xy;
  for (int i = 0; i < 300; ++i) xy.insert(xy.end(), {0.01 * i + 0.2, 0.0});  // y = 0
  for (int i = 0; i < 200; ++i) xy.insert(xy.end(), {0.0, 0.01 * i + 0.2});  // x = 0
  LineFitParams p;
  p.threshold = 0.01;
  p.max_lines = 2;
  const std::vector<Line2D> lines = fitLines2D(xy.data(), xy.size() / 2, p);
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].num_inliers, 300);
  EXPECT_NEAR(std::fabs(lines[0].angle), M_PI / 2, 1e-6);
  EXPECT_NEAR(lines[0].distance, 0.0, 1e-6);
  EXPECT_THROW(fitLines2D(xy.data(), 2, LineFitParams{-1.0, 2, 10, 100}), std::invalid_argument);
}
