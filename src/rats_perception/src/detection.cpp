// Object detection (SPEC §7). The only translation unit that includes the heavy PCL headers for
// segmentation (the floor plane) and features (boxes), so the build pays for them once.
#include "rats_perception/detection.h"
#include "rats_perception/clustering.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/features/moment_of_inertia_estimation.h>
#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

namespace rats_perception {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;


double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t k = static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

Vec3 cross(const Vec3& a, const Vec3& b) {
  return {{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}};
}

bool normalize(Vec3& a) {
  const double n = std::sqrt(dot(a, a));
  if (n < 1e-12) return false;
  for (double& x : a) x /= n;
  return true;
}

void setColumns(Mat3& m, const Vec3& c0, const Vec3& c1, const Vec3& c2) {
  for (int r = 0; r < 3; ++r) {
    m[3 * r + 0] = c0[r];
    m[3 * r + 1] = c1[r];
    m[3 * r + 2] = c2[r];
  }
}

void validate(const DetectParams& p) {
  auto bad = [](const std::string& m) { throw std::invalid_argument(m); };
  if (!(p.plane_threshold > 0)) bad("plane_threshold must be > 0 m, got " + std::to_string(p.plane_threshold));
  if (!(p.cluster_tolerance > 0)) bad("cluster_tolerance must be > 0 m, got " + std::to_string(p.cluster_tolerance));
  if (p.min_points < 1) bad("min_points must be >= 1, got " + std::to_string(p.min_points));
  if (p.max_points < p.min_points) bad("max_points must be >= min_points");
  if (p.plane_max_iterations < 1) bad("plane_max_iterations must be >= 1");
  if (p.plane_sample_points < 100) bad("plane_sample_points must be >= 100");
  if (!(p.top_tolerance >= 0)) bad("top_tolerance must be >= 0 m");
  if (p.moment_sample_points < 3) bad("moment_sample_points must be >= 3");
  const HsvRange& h = p.hsv;
  for (float x : {h.h_min, h.h_max})
    if (!(x >= 0 && x <= 360)) bad("hue limits must lie in [0, 360] degrees, got " + std::to_string(x));
  for (float x : {h.s_min, h.s_max, h.v_min, h.v_max})
    if (!(x >= 0 && x <= 1)) bad("saturation and value limits must lie in [0, 1], got " + std::to_string(x));
  if (h.s_min > h.s_max || h.v_min > h.v_max) bad("hsv_min must not exceed hsv_max in s and v");
}

Plane fitFloor(const Cloud::Ptr& sample, std::size_t step, const DetectParams& params) {
  Plane plane;
  if (sample->size() < 3) return plane;
  pcl::SACSegmentation<pcl::PointXYZ> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(params.plane_threshold);
  seg.setMaxIterations(params.plane_max_iterations);
  seg.setInputCloud(sample);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coeff;
  seg.segment(inliers, coeff);
  if (inliers.indices.size() < 3 || coeff.values.size() != 4) return plane;

  Vec3 n{{coeff.values[0], coeff.values[1], coeff.values[2]}};
  double d = coeff.values[3];
  const double len = std::sqrt(dot(n, n));
  if (len < 1e-9) return plane;
  for (double& x : n) x /= len;
  d /= len;
  if (d < 0) {  // the sensor (origin) lies above the floor: heights of objects are positive
    for (double& x : n) x = -x;
    d = -d;
  }
  plane.valid = true;
  plane.normal = n;
  plane.d = d;
  plane.num_inliers = static_cast<int>(inliers.indices.size() * step);
  return plane;
}

// PCL's oriented bounding box of a cluster; the angle step is coarse because RATS uses only the
// axes and the box, not the moment-of-inertia / eccentricity tables (their 370 projections per
// call at the default 10 degrees would cost more than the whole rest of the pipeline).
bool momentBox(const Cloud::Ptr& cloud, Vec3& center, Mat3& rot, Vec3& extent, Vec3& major) {
  pcl::MomentOfInertiaEstimation<pcl::PointXYZ> moi;
  moi.setAngleStep(180.0f);
  moi.setInputCloud(cloud);
  moi.compute();
  pcl::PointXYZ mn, mx, pos;
  Eigen::Matrix3f r;
  if (!moi.getOBB(mn, mx, pos, r)) return false;
  Eigen::Vector3f a, b, c;
  moi.getEigenVectors(a, b, c);
  // getOBB's box: local min/max in the eigenbasis, position = its centre in the cloud frame.
  center = {{pos.x, pos.y, pos.z}};
  for (int i = 0; i < 9; ++i) rot[i] = r(i / 3, i % 3);
  extent = {{mx.x - mn.x, mx.y - mn.y, mx.z - mn.z}};
  major = {{a.x(), a.y(), a.z()}};
  return true;
}

// An even subsample of at most n points (the cloud itself when it is small enough): PCL's moment
// analysis costs ~1 us per point, so a 14 000-point distractor would cost more than the rest of
// the frame; its axes from 2000 evenly spread points are the same to a fraction of a degree.
Cloud::Ptr evenSample(const Cloud::Ptr& cloud, std::size_t n) {
  if (cloud->size() <= n) return cloud;
  Cloud::Ptr out(new Cloud);
  const double step = static_cast<double>(cloud->size()) / static_cast<double>(n);
  out->reserve(n);
  for (std::size_t i = 0; i < n; ++i) out->push_back((*cloud)[static_cast<std::size_t>(i * step)]);
  out->width = static_cast<std::uint32_t>(out->size());
  out->height = 1;
  return out;
}

Detection describe(const Cloud::Ptr& cluster, const Plane& plane, const DetectParams& params) {
  Detection det;
  det.num_points = static_cast<int>(cluster->size());
  Vec3 major{{1, 0, 0}};
  const std::size_t n_moment = static_cast<std::size_t>(params.moment_sample_points);
  if (!momentBox(evenSample(cluster, n_moment), det.obb_center, det.obb_rotation, det.obb_extent, major)) return det;
  det.center = det.obb_center;
  det.rotation = det.obb_rotation;
  det.extent = det.obb_extent;
  det.top_center = det.obb_center;
  det.num_top_points = det.num_points;
  if (!plane.valid) return det;

  // Floor-aligned box. Heights above the floor; the long axis from PCL's moment-of-inertia
  // analysis of the cluster flattened onto the floor (its major axis is the footprint's); the
  // footprint from robust extremes of all points along the axes (side faces project onto the
  // footprint's edges, so a partial, oblique view still spans it); depth noise spreads the
  // points symmetrically, so the midrange stays unbiased.
  const Vec3& n = plane.normal;
  std::vector<double> heights(cluster->size());
  Cloud::Ptr flat(new Cloud);
  flat->reserve(cluster->size());
  for (std::size_t i = 0; i < cluster->size(); ++i) {
    const pcl::PointXYZ& p = (*cluster)[i];
    const double h = n[0] * p.x + n[1] * p.y + n[2] * p.z + plane.d;
    heights[i] = h;
    flat->push_back(pcl::PointXYZ(static_cast<float>(p.x - h * n[0]), static_cast<float>(p.y - h * n[1]),
                                  static_cast<float>(p.z - h * n[2])));
  }
  flat->width = static_cast<std::uint32_t>(flat->size());
  flat->height = 1;
  // Top height: the median of the upper points (within top_tolerance of the 90th percentile);
  // the percentile alone sits ~1.3 sigma of depth noise above the face.
  const double h90 = quantile(heights, 0.9);
  std::vector<double> upper;
  for (double h : heights)
    if (h >= h90 - params.top_tolerance) upper.push_back(h);
  const double h_top = std::max(0.0, quantile(upper, 0.5));

  Vec3 a = major;
  {
    Vec3 c, e;
    Mat3 r;
    if (flat->size() >= 3) momentBox(evenSample(flat, n_moment), c, r, e, a);
  }
  const double an = dot(a, n);
  for (int k = 0; k < 3; ++k) a[k] -= an * n[k];
  if (!normalize(a)) {  // degenerate: any direction in the plane
    a = std::fabs(n[0]) < 0.9 ? Vec3{{1, 0, 0}} : Vec3{{0, 1, 0}};
    const double k0 = dot(a, n);
    for (int k = 0; k < 3; ++k) a[k] -= k0 * n[k];
    normalize(a);
  }
  Vec3 b = cross(n, a);

  std::vector<double> u, v;
  u.reserve(cluster->size());
  v.reserve(cluster->size());
  for (const pcl::PointXYZ& p : *cluster) {
    const Vec3 q{{p.x, p.y, p.z}};
    u.push_back(dot(q, a));
    v.push_back(dot(q, b));
  }
  const double u_lo = quantile(u, 0.01), u_hi = quantile(u, 0.99);
  const double v_lo = quantile(v, 0.01), v_hi = quantile(v, 0.99);
  const double uc = 0.5 * (u_lo + u_hi), vc = 0.5 * (v_lo + v_hi);
  for (int k = 0; k < 3; ++k) {
    const double in_plane = uc * a[k] + vc * b[k] - plane.d * n[k];  // on the floor
    det.center[k] = in_plane + 0.5 * h_top * n[k];
    det.top_center[k] = in_plane + h_top * n[k];
  }
  double l = u_hi - u_lo, w = v_hi - v_lo;
  if (w > l) {  // keep the long axis first
    std::swap(l, w);
    a = b;
    b = cross(n, a);
  }
  det.extent = {{l, w, h_top}};
  setColumns(det.rotation, a, b, n);
  det.num_top_points = 0;
  for (double h : heights)
    if (h >= h_top - params.top_tolerance) ++det.num_top_points;
  return det;
}

}  // namespace

DetectResult detectObjects(const CloudView& cloud, const DetectParams& params) {
  // PCL prints an error per rejected RANSAC sample on degenerate input (thousands of lines):
  // "nothing found" is reported through the result instead.
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);  // (process-wide)
  validate(params);
  DetectResult result;
  const std::size_t n = cloud.size();
  if (n > 0 && cloud.data == nullptr) throw std::invalid_argument("cloud has points but no data");

  // One pass over the buffer: count finite points, keep an even subsample for the floor fit
  // (a floor fits as well from a few thousand points as from 300000, and RANSAC's cost is per
  // point and iteration) and the points of the object's colour (the floor has other colours,
  // so only those need the floor test later).
  const std::size_t step = std::max<std::size_t>(1, n / static_cast<std::size_t>(params.plane_sample_points));
  Cloud::Ptr sample(new Cloud);
  sample->reserve(n / step + 1);
  Cloud::Ptr colour(new Cloud);
  for (std::size_t i = 0; i < n; ++i) {
    float x, y, z;
    cloud.xyz(i, x, y, z);
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) continue;
    ++result.num_valid;
    if (i % step == 0) sample->push_back(pcl::PointXYZ(x, y, z));
    float r, g, b, hh, s, v;
    cloud.rgb(i, r, g, b);
    rgbToHsv(r, g, b, hh, s, v);
    if (params.hsv.contains(hh, s, v)) colour->push_back(pcl::PointXYZ(x, y, z));
  }
  sample->width = static_cast<std::uint32_t>(sample->size());
  sample->height = 1;
  result.num_colour = colour->size();
  if (colour->empty()) return result;

  // Floor removal (the floor has other colours, so only the coloured points need the test).
  result.plane = fitFloor(sample, step, params);
  Cloud::Ptr cand(new Cloud);
  cand->reserve(colour->size());
  for (const pcl::PointXYZ& p : *colour) {
    if (result.plane.valid) {
      const Vec3& nn = result.plane.normal;
      const double h = nn[0] * p.x + nn[1] * p.y + nn[2] * p.z + result.plane.d;
      if (h <= params.plane_threshold) continue;
    }
    cand->push_back(p);
  }
  cand->width = static_cast<std::uint32_t>(cand->size());
  cand->height = 1;
  result.num_candidates = cand->size();
  if (cand->size() < static_cast<std::size_t>(params.min_points)) return result;

  // Euclidean clusters on a voxel grid (the same partition as PCL's k-d tree extraction,
  // without its cost on a large distractor of the object's colour: clustering.h).
  std::vector<std::array<float, 3>> pts(cand->size());
  for (std::size_t i = 0; i < cand->size(); ++i) pts[i] = {{(*cand)[i].x, (*cand)[i].y, (*cand)[i].z}};
  const std::vector<std::vector<int>> clusters =
      euclideanClusters(pts, params.cluster_tolerance, params.min_points, params.max_points);

  for (const std::vector<int>& idx : clusters) {
    Cloud::Ptr c(new Cloud);
    c->reserve(idx.size());
    for (int i : idx) c->push_back((*cand)[static_cast<std::size_t>(i)]);
    c->width = static_cast<std::uint32_t>(c->size());
    c->height = 1;
    result.detections.push_back(describe(c, result.plane, params));
  }
  std::stable_sort(result.detections.begin(), result.detections.end(),
                   [](const Detection& x, const Detection& y) { return x.num_points > y.num_points; });
  return result;
}

}  // namespace rats_perception
