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

namespace rats_perception
{
namespace
{

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

// The order statistic k = round(q (n - 1)) of v, reordering v (no copy; the value does not depend
// on v's order, so several quantiles of one vector can be taken one after the other).
double quantile(std::vector<double>& v, double q)
{
  if (v.empty())
    return 0.0;
  const std::size_t k = static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

Vec3 cross(const Vec3& a, const Vec3& b)
{
  return { { a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0] } };
}

bool normalize(Vec3& a)
{
  const double n = std::sqrt(dot(a, a));
  if (n < 1e-12)
    return false;
  for (double& x : a)
    x /= n;
  return true;
}

void setColumns(Mat3& m, const Vec3& c0, const Vec3& c1, const Vec3& c2)
{
  for (int r = 0; r < 3; ++r)
  {
    m[3 * r + 0] = c0[r];
    m[3 * r + 1] = c1[r];
    m[3 * r + 2] = c2[r];
  }
}

void validate(const DetectParams& p)
{
  auto bad = [](const std::string& m) { throw std::invalid_argument(m); };
  if (!(p.plane_threshold > 0))
    bad("plane_threshold must be > 0 m, got " + std::to_string(p.plane_threshold));
  if (!(p.cluster_tolerance > 0))
    bad("cluster_tolerance must be > 0 m, got " + std::to_string(p.cluster_tolerance));
  if (p.min_points < 1)
    bad("min_points must be >= 1, got " + std::to_string(p.min_points));
  if (p.max_points < p.min_points)
    bad("max_points must be >= min_points");
  if (p.plane_max_iterations < 1)
    bad("plane_max_iterations must be >= 1");
  if (p.plane_sample_points < 100)
    bad("plane_sample_points must be >= 100");
  if (!(p.top_tolerance >= 0))
    bad("top_tolerance must be >= 0 m");
  if (p.moment_sample_points < 3)
    bad("moment_sample_points must be >= 3");
  if (!(p.max_footprint >= 0))
    bad("max_footprint must be >= 0 m (0: off), got " + std::to_string(p.max_footprint));
  const HsvRange& h = p.hsv;
  for (float x : { h.h_min, h.h_max })
    if (!(x >= 0 && x <= 360))
      bad("hue limits must lie in [0, 360] degrees, got " + std::to_string(x));
  for (float x : { h.s_min, h.s_max, h.v_min, h.v_max })
    if (!(x >= 0 && x <= 1))
      bad("saturation and value limits must lie in [0, 1], got " + std::to_string(x));
  if (h.s_min > h.s_max || h.v_min > h.v_max)
    bad("hsv_min must not exceed hsv_max in s and v");
}

Plane fitFloor(const Cloud::Ptr& sample, std::size_t step, const DetectParams& params)
{
  Plane plane;
  if (sample->size() < 3)
    return plane;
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
  if (inliers.indices.size() < 3 || coeff.values.size() != 4)
    return plane;

  Vec3 n{ { coeff.values[0], coeff.values[1], coeff.values[2] } };
  double d = coeff.values[3];
  const double len = std::sqrt(dot(n, n));
  if (len < 1e-9)
    return plane;
  for (double& x : n)
    x /= len;
  d /= len;
  if (d < 0)
  {  // the sensor (origin) lies above the floor: heights of objects are positive
    for (double& x : n)
      x = -x;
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
// ``indices``: the points of ``cloud`` to use (null: all), read in place.
bool momentBox(const Cloud::ConstPtr& cloud, const pcl::IndicesPtr& indices, Vec3& center, Mat3& rot, Vec3& extent,
               Vec3& major)
{
  pcl::MomentOfInertiaEstimation<pcl::PointXYZ> moi;
  moi.setAngleStep(180.0f);
  moi.setInputCloud(cloud);
  if (indices)
    moi.setIndices(indices);
  moi.compute();
  pcl::PointXYZ mn, mx, pos;
  Eigen::Matrix3f r;
  if (!moi.getOBB(mn, mx, pos, r))
    return false;
  Eigen::Vector3f a, b, c;
  moi.getEigenVectors(a, b, c);
  // getOBB's box: local min/max in the eigenbasis, position = its centre in the cloud frame.
  center = { { pos.x, pos.y, pos.z } };
  for (int i = 0; i < 9; ++i)
    rot[i] = r(i / 3, i % 3);
  extent = { { mx.x - mn.x, mx.y - mn.y, mx.z - mn.z } };
  major = { { a.x(), a.y(), a.z() } };
  return true;
}

// Positions in idx of an even subsample of at most n of its points (all of them when there are
// few enough): PCL's moment analysis costs ~1 us per point, so a 14 000-point distractor would
// cost more than the rest of the frame; its axes from 2000 evenly spread points are the same to
// a fraction of a degree.
std::vector<std::size_t> evenSample(std::size_t size, std::size_t n)
{
  std::vector<std::size_t> out;
  if (size <= n)
  {
    out.resize(size);
    for (std::size_t i = 0; i < size; ++i)
      out[i] = i;
    return out;
  }
  const double step = static_cast<double>(size) / static_cast<double>(n);
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    out.push_back(static_cast<std::size_t>(i * step));
  return out;
}

// Two orthogonal unit directions in the plane.
void planeAxes(const Vec3& n, Vec3& e1, Vec3& e2)
{
  e1 = std::fabs(n[0]) < 0.9 ? Vec3{ { 1, 0, 0 } } : Vec3{ { 0, 1, 0 } };
  const double k = dot(e1, n);
  for (int i = 0; i < 3; ++i)
    e1[i] -= k * n[i];
  normalize(e1);
  e2 = cross(n, e1);
}

// Early rejection (DetectParams::max_footprint), from one projection per floor direction and two
// order statistics, before any moment analysis. describe() takes a box's l and w as the 1 %..99 %
// spans of the points along its floor axes, so at most 4 % of the points (+2 from rounding) lie
// outside the l x w rectangle; along any floor direction e the 10 %..90 % span of the points then
// lies within the rectangle's projection, <= sqrt(l^2 + w^2), once 10 % of the points exceed that
// 4 % + 2, i.e. from kMinRejectPoints points on. A span above the limit therefore proves that the
// box's diagonal exceeds it (smaller clusters cost little to describe and are never rejected).
constexpr std::size_t kMinRejectPoints = 100;

bool footprintExceeds(const Cloud& cand, const std::vector<int>& idx, const Plane& plane, double limit,
                      std::vector<double>& work)
{
  if (!(limit > 0) || !plane.valid || idx.size() < kMinRejectPoints)
    return false;
  Vec3 e1, e2;
  planeAxes(plane.normal, e1, e2);
  work.resize(idx.size());
  for (const Vec3& e : { e1, e2 })
  {
    for (std::size_t i = 0; i < idx.size(); ++i)
    {
      const pcl::PointXYZ& p = cand[static_cast<std::size_t>(idx[i])];
      work[i] = e[0] * p.x + e[1] * p.y + e[2] * p.z;
    }
    const double lo = quantile(work, 0.1), hi = quantile(work, 0.9);
    if (hi - lo > limit * (1.0 + 1e-9))
      return true;  // (rounding never rejects a box at the limit)
  }
  return false;
}

// Heights of the points idx of cand above the plane.
std::vector<double> heightsAbove(const Cloud& cand, const std::vector<int>& idx, const Plane& plane)
{
  const Vec3& n = plane.normal;
  std::vector<double> heights(idx.size());
  for (std::size_t i = 0; i < idx.size(); ++i)
  {
    const pcl::PointXYZ& p = cand[static_cast<std::size_t>(idx[i])];
    heights[i] = n[0] * p.x + n[1] * p.y + n[2] * p.z + plane.d;
  }
  return heights;
}

// The subsample (positions in idx, heights[i] that of idx[i]) flattened onto the floor.
Cloud::Ptr flattened(const Cloud& cand, const std::vector<int>& idx, const std::vector<std::size_t>& sample,
                     const std::vector<double>& heights, const Vec3& n)
{
  Cloud::Ptr flat(new Cloud);
  flat->reserve(sample.size());
  for (std::size_t i : sample)
  {
    const pcl::PointXYZ& p = cand[static_cast<std::size_t>(idx[i])];
    const double h = heights[i];
    flat->push_back(pcl::PointXYZ(static_cast<float>(p.x - h * n[0]), static_cast<float>(p.y - h * n[1]),
                                  static_cast<float>(p.z - h * n[2])));
  }
  flat->width = static_cast<std::uint32_t>(flat->size());
  flat->height = 1;
  return flat;
}

// Top height: the median of the upper points (within top_tolerance of the 90th percentile); the
// percentile alone sits ~1.3 sigma of depth noise above the face. Reorders heights.
double topHeight(std::vector<double>& heights, double top_tolerance)
{
  const double h90 = quantile(heights, 0.9);
  std::vector<double> upper;
  for (double h : heights)
    if (h >= h90 - top_tolerance)
      upper.push_back(h);
  return std::max(0.0, quantile(upper, 0.5));
}

// The unit long axis in the floor plane (normal n): the major axis of PCL's moment analysis of the
// flattened points (the footprint's), else that of the whole cluster (major) laid into the plane,
// else any direction in the plane.
Vec3 floorAxis(const Cloud::Ptr& flat, const Vec3& major, const Vec3& n)
{
  Vec3 a = major;
  {
    Vec3 c, e;
    Mat3 r;
    if (flat->size() >= 3)
      momentBox(flat, nullptr, c, r, e, a);
  }
  const double an = dot(a, n);
  for (int k = 0; k < 3; ++k)
    a[k] -= an * n[k];
  if (!normalize(a))
  {  // degenerate: any direction in the plane
    Vec3 unused;
    planeAxes(n, a, unused);
  }
  return a;
}

// The floor-aligned box of det's points idx with long axis a and top height h_top: the footprint
// from robust extremes (1 %..99 %) of all points along the floor axes (side faces project onto
// the footprint's edges, so a partial, oblique view still spans it); depth noise spreads the
// points symmetrically, so the midrange stays unbiased.
void floorBox(const Cloud& cand, const std::vector<int>& idx, const Plane& plane, double h_top, Vec3 a, Detection& det)
{
  const Vec3& n = plane.normal;
  Vec3 b = cross(n, a);
  std::vector<double> u(idx.size()), v(idx.size());
  for (std::size_t i = 0; i < idx.size(); ++i)
  {
    const pcl::PointXYZ& p = cand[static_cast<std::size_t>(idx[i])];
    const Vec3 q{ { p.x, p.y, p.z } };
    u[i] = dot(q, a);
    v[i] = dot(q, b);
  }
  const double u_lo = quantile(u, 0.01), u_hi = quantile(u, 0.99);
  const double v_lo = quantile(v, 0.01), v_hi = quantile(v, 0.99);
  const double uc = 0.5 * (u_lo + u_hi), vc = 0.5 * (v_lo + v_hi);
  for (int k = 0; k < 3; ++k)
  {
    const double in_plane = uc * a[k] + vc * b[k] - plane.d * n[k];  // on the floor
    det.center[k] = in_plane + 0.5 * h_top * n[k];
    det.top_center[k] = in_plane + h_top * n[k];
  }
  double l = u_hi - u_lo, w = v_hi - v_lo;
  if (w > l)
  {  // keep the long axis first
    std::swap(l, w);
    a = b;
    b = cross(n, a);
  }
  det.extent = { { l, w, h_top } };
  setColumns(det.rotation, a, b, n);
}

// The box of the cluster idx (indices into cand), read in place: only the moment analysis'
// subsamples are copied (the flattened one has to be).
Detection describe(const Cloud::ConstPtr& cand, const std::vector<int>& idx, const Plane& plane,
                   const DetectParams& params)
{
  Detection det;
  det.num_points = static_cast<int>(idx.size());
  Vec3 major{ { 1, 0, 0 } };
  const std::vector<std::size_t> sample = evenSample(idx.size(), static_cast<std::size_t>(params.moment_sample_points));
  pcl::IndicesPtr sample_idx(new pcl::Indices);
  sample_idx->reserve(sample.size());
  for (std::size_t i : sample)
    sample_idx->push_back(idx[i]);
  if (!momentBox(cand, sample_idx, det.obb_center, det.obb_rotation, det.obb_extent, major))
    return det;
  det.center = det.obb_center;
  det.rotation = det.obb_rotation;
  det.extent = det.obb_extent;
  det.top_center = det.obb_center;
  det.num_top_points = det.num_points;
  if (!plane.valid)
    return det;

  // Floor-aligned box: heights above the floor, the long axis from the cluster flattened onto
  // the floor, the footprint along it.
  std::vector<double> heights = heightsAbove(*cand, idx, plane);
  const Cloud::Ptr flat = flattened(*cand, idx, sample, heights, plane.normal);
  const double h_top = topHeight(heights, params.top_tolerance);
  floorBox(*cand, idx, plane, h_top, floorAxis(flat, major, plane.normal), det);
  det.num_top_points = 0;
  for (double h : heights)
    if (h >= h_top - params.top_tolerance)
      ++det.num_top_points;
  return det;
}

// One pass over the buffer: counts the finite points (num_valid), keeps an even subsample for the
// floor fit (a floor fits as well from a few thousand points as from 300000, and RANSAC's cost is
// per point and iteration; every step-th point, if finite) and the points of the object's colour
// (the floor has other colours, so only those need the floor test later).
struct Scan
{
  std::size_t step = 1;
  Cloud::Ptr sample{ new Cloud };
  Cloud::Ptr colour{ new Cloud };
  std::size_t num_valid = 0;
};

Scan scan(const CloudView& cloud, const DetectParams& params)
{
  const std::size_t n = cloud.size();
  Scan s;
  s.step = std::max<std::size_t>(1, n / static_cast<std::size_t>(params.plane_sample_points));
  const std::size_t step = s.step;
  Cloud& sample = *s.sample;
  Cloud& colour = *s.colour;
  sample.reserve(n / step + 1);
  std::size_t next_sample = 0;  // every step-th point (if finite) joins the floor sample
  const HsvFilter in_colour(params.hsv);
  const CloudView view = cloud;  // a local copy: its offsets stay in registers during the loop
  view.forEach([&](std::size_t i, const std::uint8_t* p) {
    const bool sampled = i == next_sample;
    if (sampled)
      next_sample += step;
    float x, y, z;
    view.xyzAt(p, x, y, z);
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
      return;
    ++s.num_valid;
    if (sampled)
      sample.push_back(pcl::PointXYZ(x, y, z));
    float r, g, b;
    view.rgbAt(p, r, g, b);
    if (in_colour(r, g, b))
      colour.push_back(pcl::PointXYZ(x, y, z));
  });
  sample.width = static_cast<std::uint32_t>(sample.size());
  sample.height = 1;
  return s;
}

// The points of colour more than plane_threshold above the floor (all of them without a floor).
Cloud::Ptr offTheFloor(const Cloud& colour, const Plane& plane, double plane_threshold)
{
  Cloud::Ptr cand(new Cloud);
  cand->reserve(colour.size());
  for (const pcl::PointXYZ& p : colour)
  {
    if (plane.valid)
    {
      const Vec3& nn = plane.normal;
      const double h = nn[0] * p.x + nn[1] * p.y + nn[2] * p.z + plane.d;
      if (h <= plane_threshold)
        continue;
    }
    cand->push_back(p);
  }
  cand->width = static_cast<std::uint32_t>(cand->size());
  cand->height = 1;
  return cand;
}

// Euclidean clusters on a voxel grid (the same partition as PCL's k-d tree extraction, without
// its cost on a large distractor of the object's colour: clustering.h).
std::vector<std::vector<int>> clustersOf(const Cloud& cand, const DetectParams& params)
{
  std::vector<std::array<float, 3>> pts(cand.size());
  for (std::size_t i = 0; i < cand.size(); ++i)
    pts[i] = { { cand[i].x, cand[i].y, cand[i].z } };
  return euclideanClusters(pts, params.cluster_tolerance, params.min_points, params.max_points);
}

}  // namespace

DetectResult detectObjects(const CloudView& cloud, const DetectParams& params)
{
  // PCL prints an error per rejected RANSAC sample on degenerate input (thousands of lines):
  // "nothing found" is reported through the result instead.
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);  // (process-wide)
  validate(params);
  DetectResult result;
  if (cloud.size() > 0 && cloud.data == nullptr)
    throw std::invalid_argument("cloud has points but no data");

  const Scan points = scan(cloud, params);
  result.num_valid = points.num_valid;
  result.num_colour = points.colour->size();
  if (points.colour->empty())
    return result;

  // Floor removal (the floor has other colours, so only the coloured points need the test).
  result.plane = fitFloor(points.sample, points.step, params);
  const Cloud::Ptr cand = offTheFloor(*points.colour, result.plane, params.plane_threshold);
  result.num_candidates = cand->size();
  if (cand->size() < static_cast<std::size_t>(params.min_points))
    return result;

  std::vector<double> work;
  for (const std::vector<int>& idx : clustersOf(*cand, params))
  {
    if (footprintExceeds(*cand, idx, result.plane, params.max_footprint, work))
    {
      ++result.num_rejected;
      continue;
    }
    result.detections.push_back(describe(cand, idx, result.plane, params));
  }
  std::stable_sort(result.detections.begin(), result.detections.end(),
                   [](const Detection& x, const Detection& y) { return x.num_points > y.num_points; });
  return result;
}

}  // namespace rats_perception
