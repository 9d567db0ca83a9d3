// Sequential RANSAC line extraction (PCL's SACMODEL_LINE) with a total-least-squares refit.
#include "rats_perception/line_fit.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_line.h>

namespace rats_perception
{
namespace
{

struct Pt
{
  double x, y;
};

// Total least squares line of pts, weighted by w (nullptr: every weight 1; points of weight <= 0
// do not count): the weighted centroid (cx, cy) and the unit direction (dx, dy). False (and the
// line unchanged) when no point has a positive weight.
bool tls(const std::vector<Pt>& pts, const double* w, double& cx, double& cy, double& dx, double& dy)
{
  double sw = 0, mx = 0, my = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
  {
    const double wi = w ? w[i] : 1.0;
    if (wi <= 0)
      continue;
    sw += wi;
    mx += wi * pts[i].x;
    my += wi * pts[i].y;
  }
  if (sw <= 0)
    return false;
  mx /= sw;
  my /= sw;
  double sxx = 0, syy = 0, sxy = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
  {
    const double wi = w ? w[i] : 1.0;
    if (wi <= 0)
      continue;
    const double ex = pts[i].x - mx, ey = pts[i].y - my;
    sxx += wi * ex * ex;
    syy += wi * ey * ey;
    sxy += wi * ex * ey;
  }
  const double t = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
  cx = mx;
  cy = my;
  dx = std::cos(t);
  dy = std::sin(t);
  return true;
}

void tlsFit(const std::vector<Pt>& pts, double& cx, double& cy, double& dx, double& dy)
{
  tls(pts, nullptr, cx, cy, dx, dy);
}

// Squared distance sum of pts to the line through (cx, cy) with unit direction (dx, dy).
double sse(const std::vector<Pt>& pts, double cx, double cy, double dx, double dy)
{
  double s = 0;
  for (const Pt& p : pts)
  {
    const double e = -(p.x - cx) * dy + (p.y - cy) * dx;
    s += e * e;
  }
  return s;
}

// A RANSAC band wide enough for the range noise can hold a slightly tilted line that bridges two
// parallel pieces (a wall and the window recess behind it) and out-scores both. Split the inliers
// into halves along the line and fit each: a straight segment gives two half-lines that agree;
// a bridge gives two lines offset by the pieces' distance. Then keep the straighter half's line.
bool bridged(const std::vector<Pt>& in, double cx, double cy, double dx, double dy, double threshold, double& ncx,
             double& ncy, double& ndx, double& ndy)
{
  if (in.size() < 8)
    return false;
  std::vector<std::pair<double, std::size_t>> order;
  order.reserve(in.size());
  for (std::size_t i = 0; i < in.size(); ++i)
    order.emplace_back((in[i].x - cx) * dx + (in[i].y - cy) * dy, i);
  std::sort(order.begin(), order.end());
  std::vector<Pt> a, b;
  for (std::size_t k = 0; k < order.size(); ++k)
    (k < order.size() / 2 ? a : b).push_back(in[order[k].second]);
  double ax, ay, adx, ady, bx, by, bdx, bdy;
  tlsFit(a, ax, ay, adx, ady);
  tlsFit(b, bx, by, bdx, bdy);
  // both half-lines evaluated at the midpoint between the halves' centroids
  const double mx = 0.5 * (ax + bx), my = 0.5 * (ay + by);
  const double da = -(mx - ax) * ady + (my - ay) * adx;  // signed offsets along each normal
  const double db = -(mx - bx) * bdy + (my - by) * bdx;
  // the two normals may point opposite ways; compare the points, not the signs
  const double pax = mx - da * -ady, pay = my - da * adx;
  const double pbx = mx - db * -bdy, pby = my - db * bdx;
  if (std::hypot(pax - pbx, pay - pby) <= threshold)
    return false;
  const bool take_a = sse(a, ax, ay, adx, ady) / a.size() <= sse(b, bx, by, bdx, bdy) / b.size();
  ncx = take_a ? ax : bx;
  ncy = take_a ? ay : by;
  ndx = take_a ? adx : bdx;
  ndy = take_a ? ady : bdy;
  return true;
}

// Tukey-weighted total least squares around the current line (scale c): points near the line
// count fully, the edge of the band (e.g. the short side walls of a recess) fades out.
void robustRefit(const std::vector<Pt>& pts, double c, double& cx, double& cy, double& dx, double& dy)
{
  std::vector<double> w(pts.size());
  for (int it = 0; it < 5; ++it)
  {
    for (std::size_t i = 0; i < pts.size(); ++i)
    {
      const double r = (-(pts[i].x - cx) * dy + (pts[i].y - cy) * dx) / c;
      w[i] = std::fabs(r) < 1.0 ? (1 - r * r) * (1 - r * r) : 0.0;
    }
    if (!tls(pts, w.data(), cx, cy, dx, dy))
      return;
  }
}

void checkParams(const double* xy, std::size_t n, const LineFitParams& params)
{
  if (!(params.threshold > 0))
    throw std::invalid_argument("threshold must be > 0 m, got " + std::to_string(params.threshold));
  if (params.max_lines < 1)
    throw std::invalid_argument("max_lines must be >= 1, got " + std::to_string(params.max_lines));
  if (params.min_inliers < 2)
    throw std::invalid_argument("min_inliers must be >= 2, got " + std::to_string(params.min_inliers));
  if (params.max_iterations < 1)
    throw std::invalid_argument("max_iterations must be >= 1");
  if (n > 0 && xy == nullptr)
    throw std::invalid_argument("points have no data");
}

// The finite ones of the n interleaved points.
std::vector<Pt> finitePoints(const double* xy, std::size_t n)
{
  std::vector<Pt> pts;
  pts.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    const double x = xy[2 * i], y = xy[2 * i + 1];
    if (std::isfinite(x) && std::isfinite(y))
      pts.push_back({ x, y });
  }
  return pts;
}

// PCL's RANSAC line in pts: a point on it (cx, cy) and its unit direction (dx, dy). False when
// RANSAC finds no model.
bool ransacLine(const std::vector<Pt>& pts, const LineFitParams& params, double& cx, double& cy, double& dx, double& dy)
{
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->reserve(pts.size());
  for (const Pt& p : pts)
    cloud->push_back(pcl::PointXYZ(static_cast<float>(p.x), static_cast<float>(p.y), 0.0f));
  cloud->width = static_cast<std::uint32_t>(cloud->size());
  cloud->height = 1;

  pcl::SampleConsensusModelLine<pcl::PointXYZ>::Ptr model(new pcl::SampleConsensusModelLine<pcl::PointXYZ>(cloud));
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, params.threshold);
  ransac.setMaxIterations(params.max_iterations);
  if (!ransac.computeModel())
    return false;
  Eigen::VectorXf coeff;
  ransac.getModelCoefficients(coeff);
  if (coeff.size() != 6)
    return false;
  cx = coeff[0];
  cy = coeff[1];
  dx = coeff[3];
  dy = coeff[4];
  const double dn = std::hypot(dx, dy);
  if (dn < 1e-12)
    return false;
  dx /= dn;
  dy /= dn;
  return true;
}

// The points of pts within threshold of the line (in), and which of pts they are (is_in).
void selectInliers(const std::vector<Pt>& pts, double threshold, double cx, double cy, double dx, double dy,
                   std::vector<Pt>& in, std::vector<char>& is_in)
{
  in.clear();
  is_in.assign(pts.size(), 0);
  for (std::size_t i = 0; i < pts.size(); ++i)
  {
    const double dist = std::fabs(-(pts[i].x - cx) * dy + (pts[i].y - cy) * dx);
    if (dist <= threshold)
    {
      in.push_back(pts[i]);
      is_in[i] = 1;
    }
  }
}

// Refits the RANSAC line on its inliers (twice per round: the refined line can gather a few
// more), replaces a line that bridges two parallel pieces by the straighter one (bridged, up to
// four rounds), then refits robustly; in and is_in are the final line's inliers in pts.
void refineLine(const std::vector<Pt>& pts, double threshold, double& cx, double& cy, double& dx, double& dy,
                std::vector<Pt>& in, std::vector<char>& is_in)
{
  for (int round = 0; round < 4; ++round)
  {
    for (int pass = 0; pass < 3; ++pass)
    {
      selectInliers(pts, threshold, cx, cy, dx, dy, in, is_in);
      if (in.size() < 2 || pass == 2)
        break;
      tlsFit(in, cx, cy, dx, dy);
    }
    double ncx, ncy, ndx, ndy;
    if (!bridged(in, cx, cy, dx, dy, threshold, ncx, ncy, ndx, ndy))
      break;
    cx = ncx;
    cy = ncy;
    dx = ndx;
    dy = ndy;
  }
  if (in.size() >= 2)
  {
    robustRefit(pts, threshold, cx, cy, dx, dy);
    selectInliers(pts, threshold, cx, cy, dx, dy, in, is_in);
  }
}

// The line through (cx, cy) with unit direction (dx, dy) in Hesse normal form (distance >= 0),
// with the extent and the distance RMS of its inliers.
Line2D hesseLine(const std::vector<Pt>& in, double cx, double cy, double dx, double dy)
{
  Line2D line;
  double nx = -dy, ny = dx;
  double r = nx * cx + ny * cy;
  if (r < 0)
  {
    nx = -nx;
    ny = -ny;
    r = -r;
  }
  line.angle = std::atan2(ny, nx);
  line.distance = r;
  line.num_inliers = static_cast<int>(in.size());
  double tmin = 1e300, tmax = -1e300, ss = 0;
  for (const Pt& p : in)
  {
    const double t = (p.x - cx) * dx + (p.y - cy) * dy;
    tmin = std::min(tmin, t);
    tmax = std::max(tmax, t);
    const double e = nx * p.x + ny * p.y - r;
    ss += e * e;
  }
  line.start[0] = cx + tmin * dx;
  line.start[1] = cy + tmin * dy;
  line.end[0] = cx + tmax * dx;
  line.end[1] = cy + tmax * dy;
  line.rms = std::sqrt(ss / static_cast<double>(in.size()));
  return line;
}

// pts without the marked ones (in order); `kept` of them stay.
std::vector<Pt> unmarked(const std::vector<Pt>& pts, const std::vector<char>& marked, std::size_t kept)
{
  std::vector<Pt> rest;
  rest.reserve(kept);
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (!marked[i])
      rest.push_back(pts[i]);
  return rest;
}

}  // namespace

std::vector<Line2D> fitLines2D(const double* xy, std::size_t n, const LineFitParams& params)
{
  // PCL prints an error per rejected RANSAC sample on degenerate input (thousands of lines):
  // "nothing found" is reported through the result instead.
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);  // (process-wide)
  checkParams(xy, n, params);
  std::vector<Pt> remaining = finitePoints(xy, n);
  std::vector<Line2D> lines;
  while (static_cast<int>(lines.size()) < params.max_lines &&
         remaining.size() >= static_cast<std::size_t>(std::max(params.min_inliers, 2)))
  {
    double cx, cy, dx, dy;
    if (!ransacLine(remaining, params, cx, cy, dx, dy))
      break;
    std::vector<Pt> in;
    std::vector<char> is_in;
    refineLine(remaining, params.threshold, cx, cy, dx, dy, in, is_in);
    if (in.size() < static_cast<std::size_t>(params.min_inliers))
      break;
    lines.push_back(hesseLine(in, cx, cy, dx, dy));
    remaining = unmarked(remaining, is_in, remaining.size() - in.size());
  }
  std::stable_sort(lines.begin(), lines.end(),
                   [](const Line2D& a, const Line2D& b) { return a.num_inliers > b.num_inliers; });
  return lines;
}

}  // namespace rats_perception
