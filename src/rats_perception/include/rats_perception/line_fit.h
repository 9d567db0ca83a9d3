// 2-D line extraction (RANSAC, PCL's line model) for the laser wall localization (SPEC §5).
// Lines in Hesse normal form: x cos(angle) + y sin(angle) = distance, distance >= 0.
#pragma once

#include <cstddef>
#include <vector>

namespace rats_perception
{

struct Line2D
{
  double angle = 0;     // rad, direction of the normal from the origin to the line, (-pi, pi]
  double distance = 0;  // m, >= 0
  int num_inliers = 0;
  double start[2] = { 0, 0 };  // extreme inliers along the line (m)
  double end[2] = { 0, 0 };
  double rms = 0;  // m, inlier distance RMS after the least-squares refit
};

struct LineFitParams
{
  double threshold = 0.02;  // m, inlier distance
  int max_lines = 4;
  int min_inliers = 10;
  int max_iterations = 500;
};

// xy: n points, interleaved x0 y0 x1 y1 ...; non-finite points are skipped. Lines are extracted
// one after the other (the inliers of each are removed), then returned sorted by inlier count.
std::vector<Line2D> fitLines2D(const double* xy, std::size_t n, const LineFitParams& params);

}  // namespace rats_perception
