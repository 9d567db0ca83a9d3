// Object detection on one XYZRGB cloud (SPEC §7): floor removal (RANSAC plane), HSV filter,
// Euclidean clustering (clustering.h), and a box per cluster from PCL's MomentOfInertiaEstimation
// (clusters too large for the object can be rejected first, DetectParams::max_footprint).
// All coordinates are in the cloud's frame (metres). ROS-free; the PCL types stay in the .cpp.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "rats_perception/cloud_view.h"

namespace rats_perception
{

using Vec3 = std::array<double, 3>;
using Mat3 = std::array<double, 9>;  // row-major; columns are the box axes

struct DetectParams
{
  HsvRange hsv;
  double plane_threshold = 0.005;  // m, RANSAC floor inlier distance
  int plane_max_iterations = 200;
  int plane_sample_points = 5000;   // the floor is fitted on an even subsample of about this many
  double cluster_tolerance = 0.01;  // m, Euclidean cluster distance
  int min_points = 30;              // smallest cluster kept
  int max_points = 1000000;         // largest cluster kept
  double top_tolerance = 0.004;     // m below the highest part that still counts as top surface
  int moment_sample_points = 2000;  // a larger cluster's box axes come from an even subsample
                                    // of this many (obb_* too); its footprint from all points
  double max_footprint = 0;         // m, 0 = off: a cluster whose floor box certainly has a longer
                                    // diagonal (sqrt(l^2 + w^2)) is counted in num_rejected and not
                                    // described (cheap statistics, no moment analysis); needs the floor
};

struct Plane
{
  bool valid = false;
  Vec3 normal{ { 0, 0, 0 } };  // unit, pointing to the camera side (the sensor origin is above it)
  double d = 0;                // normal . p + d = signed height above the plane
  int num_inliers = 0;
};

struct Detection
{
  // Floor-aligned box: rotation columns = long axis, short axis, floor normal (right-handed).
  // center is the box centre (half the height above the floor), extent = (l, w, h).
  Vec3 center{ { 0, 0, 0 } };
  Mat3 rotation{ { 1, 0, 0, 0, 1, 0, 0, 0, 1 } };
  Vec3 extent{ { 0, 0, 0 } };
  Vec3 top_center{ { 0, 0, 0 } };  // centre of the top face (footprint centre at the box height)
  int num_points = 0;
  int num_top_points = 0;  // points within top_tolerance of the top
  // PCL MomentOfInertiaEstimation's oriented bounding box of the whole cluster (raw).
  Vec3 obb_center{ { 0, 0, 0 } };
  Mat3 obb_rotation{ { 1, 0, 0, 0, 1, 0, 0, 0, 1 } };
  Vec3 obb_extent{ { 0, 0, 0 } };
};

struct DetectResult
{
  std::vector<Detection> detections;  // sorted by num_points, largest first
  Plane plane;
  std::size_t num_valid = 0;       // finite points
  std::size_t num_colour = 0;      // finite, in the HSV range
  std::size_t num_candidates = 0;  // in range and off the floor
  std::size_t num_rejected = 0;    // clusters dropped by max_footprint before describing them
};

// Throws std::invalid_argument on inconsistent parameters. An empty or all-NaN cloud gives an
// empty result (nothing found is an honest answer, not an error).
DetectResult detectObjects(const CloudView& cloud, const DetectParams& params);

}  // namespace rats_perception
