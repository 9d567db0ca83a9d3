// Argument checking and conversion shared by the pybind11 modules rats_ik._core and
// rats_ik._bench: every input is checked here (shape, NaN/inf, orthonormal rotation) and a bad
// one raises ValueError naming the argument.
#pragma once

#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "rats_ik/youbot_kinematics.h"

namespace rats_ik_py
{
namespace py = pybind11;
using rats_ik::Config;
using rats_ik::JointVector;
using rats_ik::kNumConfigs;
using rats_ik::kNumJoints;

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
constexpr double kOrthoTol = 1e-6;

inline std::string shapeOf(const py::array& a)
{
  std::ostringstream s;
  s << "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i)
    s << (i ? ", " : "") << a.shape(i);
  s << (a.ndim() == 1 ? ",)" : ")");
  return s.str();
}

// "what" or "what[index]" (index >= 0): the argument an error message names. Built only when
// there is an error, so the batch loops do not format a string per element.
inline std::string argName(const char* what, py::ssize_t index)
{
  return index < 0 ? std::string(what) : std::string(what) + "[" + std::to_string(index) + "]";
}

// Reads one 4x4 row-major pose; throws py::value_error naming the argument when it is no rigid
// transform.
inline KDL::Frame toFrame(const double* d, const char* what, py::ssize_t index = -1)
{
  for (int i = 0; i < 16; ++i)
    if (!std::isfinite(d[i]))
      throw py::value_error(argName(what, index) + " contains NaN or infinity");
  if (std::fabs(d[12]) > 1e-9 || std::fabs(d[13]) > 1e-9 || std::fabs(d[14]) > 1e-9 || std::fabs(d[15] - 1.0) > 1e-9)
    throw py::value_error(argName(what, index) + " is not a homogeneous transform: its last row must be [0, 0, 0, 1]");
  double worst = 0.0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
    {
      double s = 0.0;
      for (int k = 0; k < 3; ++k)
        s += d[4 * k + i] * d[4 * k + j];
      worst = std::max(worst, std::fabs(s - (i == j ? 1.0 : 0.0)));
    }
  const double det =
      d[0] * (d[5] * d[10] - d[6] * d[9]) - d[1] * (d[4] * d[10] - d[6] * d[8]) + d[2] * (d[4] * d[9] - d[5] * d[8]);
  if (worst > kOrthoTol || det < 0.0)
  {
    std::ostringstream s;
    s << argName(what, index) << ": the rotation part is not orthonormal (max |R^T R - I| = " << worst
      << ", det = " << det << "; tolerance " << kOrthoTol << ")";
    throw py::value_error(s.str());
  }
  return KDL::Frame(KDL::Rotation(d[0], d[1], d[2], d[4], d[5], d[6], d[8], d[9], d[10]),
                    KDL::Vector(d[3], d[7], d[11]));
}

inline KDL::Frame frameArg(const py::object& obj, const char* what)
{
  Array a = Array::ensure(obj);
  if (!a)
    throw py::value_error(std::string(what) + " must be a 4x4 array of numbers");
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw py::value_error(std::string(what) + " must be a 4x4 homogeneous transform, got shape " + shapeOf(a));
  return toFrame(a.data(), what);
}

// (N, 4, 4) poses.
inline std::vector<KDL::Frame> framesArg(const py::object& obj, const char* what)
{
  Array a = Array::ensure(obj);
  if (!a)
    throw py::value_error(std::string(what) + " must be an (N, 4, 4) array of numbers");
  if (a.ndim() != 3 || a.shape(1) != 4 || a.shape(2) != 4)
    throw py::value_error(std::string(what) + " must have shape (N, 4, 4), got " + shapeOf(a));
  std::vector<KDL::Frame> out(a.shape(0));
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    out[i] = toFrame(a.data() + 16 * i, what, i);
  return out;
}

inline void jointsFrom(const double* d, JointVector* q, const char* what, py::ssize_t index = -1)
{
  for (int i = 0; i < kNumJoints; ++i)
  {
    if (!std::isfinite(d[i]))
      throw py::value_error(argName(what, index) + " contains NaN or infinity");
    (*q)[i] = d[i];
  }
}

inline JointVector jointsArg(const py::object& obj, const char* what)
{
  Array a = Array::ensure(obj);
  if (!a)
    throw py::value_error(std::string(what) + " must be 5 joint angles (rad)");
  if (a.ndim() != 1 || a.shape(0) != kNumJoints)
    throw py::value_error(std::string(what) + " must be 5 joint angles (rad), got shape " + shapeOf(a));
  JointVector q;
  jointsFrom(a.data(), &q, what);
  return q;
}

inline Array frameOut(const KDL::Frame& f, double* out = nullptr)
{
  Array a;
  if (!out)
  {
    a = Array({ 4, 4 });
    out = a.mutable_data();
  }
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
      out[4 * i + j] = f.M(i, j);
    out[4 * i + 3] = f.p(i);
  }
  out[12] = out[13] = out[14] = 0.0;
  out[15] = 1.0;
  return a;
}

inline Array jointsOut(const JointVector& q)
{
  Array a(kNumJoints);
  std::copy(q.begin(), q.end(), a.mutable_data());
  return a;
}

inline Config configArg(int c)
{
  if (c < 0 || c >= kNumConfigs)
    throw py::value_error("config must be 0..3 (front_elbow_up, front_elbow_down, back_elbow_up, back_elbow_down)");
  return static_cast<Config>(c);
}

inline std::unique_ptr<JointVector> optionalJoints(const py::object& obj, const char* what)
{
  if (obj.is_none())
    return nullptr;
  return std::make_unique<JointVector>(jointsArg(obj, what));
}

}  // namespace rats_ik_py
