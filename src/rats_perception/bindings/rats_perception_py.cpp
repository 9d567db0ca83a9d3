// pybind11 module rats_perception._core: the ROS-free C++ core for Python. Input checks that
// need numpy's view of the data live here; the friendly API (and its docs) is rats_perception.
// C++ std::invalid_argument becomes Python ValueError.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <stdexcept>
#include <string>

#include "rats_perception/detection.h"
#include "rats_perception/line_fit.h"

namespace py = pybind11;
using namespace rats_perception;

namespace
{

py::array_t<double> vec(const Vec3& v)
{
  py::array_t<double> a(3);
  auto m = a.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < 3; ++i)
    m(i) = v[static_cast<std::size_t>(i)];
  return a;
}

py::array_t<double> mat(const Mat3& r)
{
  py::array_t<double> a({ 3, 3 });
  auto m = a.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < 3; ++i)
    for (py::ssize_t j = 0; j < 3; ++j)
      m(i, j) = r[static_cast<std::size_t>(3 * i + j)];
  return a;
}

HsvRange hsvRange(const std::array<float, 3>& lo, const std::array<float, 3>& hi)
{
  HsvRange h;
  h.h_min = lo[0];
  h.s_min = lo[1];
  h.v_min = lo[2];
  h.h_max = hi[0];
  h.s_max = hi[1];
  h.v_max = hi[2];
  return h;
}

// layout "float6": arr is float32 (N, 6) x y z r g b.
CloudView float6View(const py::array& arr)
{
  if (arr.ndim() != 2 || arr.shape(1) != 6 || !py::isinstance<py::array_t<float>>(arr) || arr.itemsize() != 4)
    throw std::invalid_argument("float6 layout needs a float32 array of shape (N, 6)");
  CloudView view;
  view.data = static_cast<const std::uint8_t*>(arr.data());
  view.rows = static_cast<std::size_t>(arr.shape(0));
  view.cols = 1;
  view.row_stride = arr.strides(0);
  view.col_stride = 0;
  const auto c = static_cast<std::size_t>(arr.strides(1));
  if (arr.strides(1) <= 0)
    throw std::invalid_argument("float6 layout needs a positive column stride");
  view.off_x = 0;
  view.off_y = c;
  view.off_z = 2 * c;
  view.packed_rgb = false;
  view.off_r = 3 * c;
  view.off_g = 4 * c;
  view.off_b = 5 * c;
  return view;
}

// layout "packed": arr is a 1-D or 2-D structured array (one item per point) and offsets =
// (x, y, z, rgb) byte offsets in an item.
CloudView packedView(const py::array& arr, const std::vector<std::size_t>& offsets)
{
  if (offsets.size() != 4)
    throw std::invalid_argument("packed layout needs 4 offsets (x, y, z, rgb)");
  for (std::size_t o : offsets)
    if (o + 4 > static_cast<std::size_t>(arr.itemsize()))
      throw std::invalid_argument("field offset " + std::to_string(o) + " outside the point (" +
                                  std::to_string(arr.itemsize()) + " bytes)");
  CloudView view;
  view.data = static_cast<const std::uint8_t*>(arr.data());
  if (arr.ndim() == 1)
  {
    view.rows = 1;
    view.cols = static_cast<std::size_t>(arr.shape(0));
    view.row_stride = 0;
    view.col_stride = arr.strides(0);
  }
  else if (arr.ndim() == 2)
  {
    view.rows = static_cast<std::size_t>(arr.shape(0));
    view.cols = static_cast<std::size_t>(arr.shape(1));
    view.row_stride = arr.strides(0);
    view.col_stride = arr.strides(1);
  }
  else
  {
    throw std::invalid_argument("packed layout needs a 1-D or 2-D array of points");
  }
  view.off_x = offsets[0];
  view.off_y = offsets[1];
  view.off_z = offsets[2];
  view.packed_rgb = true;
  view.off_rgb = offsets[3];
  return view;
}

CloudView cloudView(const py::array& arr, const std::string& layout, const std::vector<std::size_t>& offsets)
{
  if (layout == "float6")
    return float6View(arr);
  if (layout == "packed")
    return packedView(arr, offsets);
  throw std::invalid_argument("layout must be 'float6' or 'packed', got '" + layout + "'");
}

py::dict detectionDict(const Detection& d)
{
  py::dict o;
  o["center"] = vec(d.center);
  o["rotation"] = mat(d.rotation);
  o["extent"] = vec(d.extent);
  o["top_center"] = vec(d.top_center);
  o["num_points"] = d.num_points;
  o["num_top_points"] = d.num_top_points;
  o["obb_center"] = vec(d.obb_center);
  o["obb_rotation"] = mat(d.obb_rotation);
  o["obb_extent"] = vec(d.obb_extent);
  return o;
}

py::dict resultDict(const DetectResult& res)
{
  py::list dets;
  for (const Detection& d : res.detections)
    dets.append(detectionDict(d));
  py::dict out;
  out["detections"] = dets;
  if (res.plane.valid)
  {
    py::dict pl;
    pl["normal"] = vec(res.plane.normal);
    pl["d"] = res.plane.d;
    pl["num_inliers"] = res.plane.num_inliers;
    out["plane"] = pl;
  }
  else
  {
    out["plane"] = py::none();
  }
  out["num_valid"] = res.num_valid;
  out["num_colour"] = res.num_colour;
  out["num_candidates"] = res.num_candidates;
  out["num_rejected"] = res.num_rejected;
  return out;
}

py::dict detect(py::array arr, const std::string& layout, std::vector<std::size_t> offsets,
                std::array<float, 3> hsv_min, std::array<float, 3> hsv_max, double plane_threshold,
                double cluster_tolerance, int min_points, int max_points, double top_tolerance,
                int plane_max_iterations, int plane_sample_points, double max_footprint)
{
  const CloudView view = cloudView(arr, layout, offsets);
  DetectParams p;
  p.hsv = hsvRange(hsv_min, hsv_max);
  p.plane_threshold = plane_threshold;
  p.cluster_tolerance = cluster_tolerance;
  p.min_points = min_points;
  p.max_points = max_points;
  p.top_tolerance = top_tolerance;
  p.plane_max_iterations = plane_max_iterations;
  p.plane_sample_points = plane_sample_points;
  p.max_footprint = max_footprint;

  DetectResult res;
  {
    py::gil_scoped_release release;  // the caller keeps arr alive; other threads may run
    res = detectObjects(view, p);
  }
  return resultDict(res);
}

py::list fitLines(py::array_t<double, py::array::c_style | py::array::forcecast> pts, double threshold, int max_lines,
                  int min_inliers, int max_iterations)
{
  if (pts.ndim() != 2 || pts.shape(1) != 2)
    throw std::invalid_argument("points must have shape (N, 2), got ndim " + std::to_string(pts.ndim()));
  LineFitParams p;
  p.threshold = threshold;
  p.max_lines = max_lines;
  p.min_inliers = min_inliers;
  p.max_iterations = max_iterations;
  std::vector<Line2D> lines;
  {
    py::gil_scoped_release release;
    lines = fitLines2D(pts.data(), static_cast<std::size_t>(pts.shape(0)), p);
  }
  py::list out;
  for (const Line2D& l : lines)
  {
    py::dict o;
    o["angle"] = l.angle;
    o["distance"] = l.distance;
    o["num_inliers"] = l.num_inliers;
    o["start"] = py::make_tuple(l.start[0], l.start[1]);
    o["end"] = py::make_tuple(l.end[0], l.end[1]);
    o["rms"] = l.rms;
    out.append(o);
  }
  return out;
}

// The defaults of the parameters detect_objects takes: those of a default DetectParams (the one
// place they are written down, detection.h).
py::dict detectDefaults()
{
  const DetectParams d;
  py::dict o;
  o["plane_threshold"] = d.plane_threshold;
  o["cluster_tolerance"] = d.cluster_tolerance;
  o["min_points"] = d.min_points;
  o["max_points"] = d.max_points;
  o["top_tolerance"] = d.top_tolerance;
  o["plane_max_iterations"] = d.plane_max_iterations;
  o["plane_sample_points"] = d.plane_sample_points;
  o["max_footprint"] = d.max_footprint;
  return o;
}

// Those of fit_lines_2d: a default LineFitParams (line_fit.h).
py::dict lineFitDefaults()
{
  const LineFitParams d;
  py::dict o;
  o["threshold"] = d.threshold;
  o["max_lines"] = d.max_lines;
  o["min_inliers"] = d.min_inliers;
  o["max_iterations"] = d.max_iterations;
  return o;
}

}  // namespace

PYBIND11_MODULE(_core, m)
{
  m.doc() = "RATS perception core (PCL): object detection and 2-D line fitting";
  const DetectParams d;  // the defaults below are the C++ core's (detection.h, line_fit.h)
  m.def("detect_objects", &detect, py::arg("cloud"), py::arg("layout"), py::arg("offsets"), py::arg("hsv_min"),
        py::arg("hsv_max"), py::arg("plane_threshold") = d.plane_threshold,
        py::arg("cluster_tolerance") = d.cluster_tolerance, py::arg("min_points") = d.min_points,
        py::arg("max_points") = d.max_points, py::arg("top_tolerance") = d.top_tolerance,
        py::arg("plane_max_iterations") = d.plane_max_iterations,
        py::arg("plane_sample_points") = d.plane_sample_points, py::arg("max_footprint") = d.max_footprint,
        "Low-level detection; use rats_perception.detect_objects.");
  m.def("detect_defaults", &detectDefaults, "The C++ defaults of detect_objects' parameters (a fresh dict).");
  const LineFitParams l;
  m.def("fit_lines_2d", &fitLines, py::arg("points"), py::arg("threshold") = l.threshold,
        py::arg("max_lines") = l.max_lines, py::arg("min_inliers") = l.min_inliers,
        py::arg("max_iterations") = l.max_iterations, "Low-level line fitting; use rats_perception.fit_lines_2d.");
  m.def("line_fit_defaults", &lineFitDefaults, "The C++ defaults of fit_lines_2d's parameters (a fresh dict).");
  m.def(
      "rgb_to_hsv",
      [](float r, float g, float b) {
        float h, s, v;
        rgbToHsv(r, g, b, h, s, v);
        return py::make_tuple(h, s, v);
      },
      py::arg("r"), py::arg("g"), py::arg("b"), "PCL's RGB (0-255) to HSV (deg, 0-1, 0-1).");
}
