// pybind11 module rats_ik._core: the C++ kinematics core for Python. Every input is checked here
// (shape, NaN/inf, orthonormal rotation) and a bad one raises ValueError with a message, so the
// core itself can assume proper rigid transforms. The Python API lives in rats_ik/__init__.py.
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>

#include "rats_ik/youbot_kinematics.h"

namespace py = pybind11;
using rats_ik::Config;
using rats_ik::JointVector;
using rats_ik::kNumConfigs;
using rats_ik::kNumJoints;
using rats_ik::Status;
using rats_ik::YoubotKinematics;

namespace
{
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
constexpr double kOrthoTol = 1e-6;

std::string shapeOf(const py::array& a)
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
std::string argName(const char* what, py::ssize_t index)
{
  return index < 0 ? std::string(what) : std::string(what) + "[" + std::to_string(index) + "]";
}

// Reads one 4x4 row-major pose; throws py::value_error naming the argument when it is no rigid
// transform.
KDL::Frame toFrame(const double* d, const char* what, py::ssize_t index = -1)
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
  const double det = d[0] * (d[5] * d[10] - d[6] * d[9]) - d[1] * (d[4] * d[10] - d[6] * d[8]) +
                     d[2] * (d[4] * d[9] - d[5] * d[8]);
  if (worst > kOrthoTol || det < 0.0)
  {
    std::ostringstream s;
    s << argName(what, index) << ": the rotation part is not orthonormal (max |R^T R - I| = " << worst << ", det = " << det
      << "; tolerance " << kOrthoTol << ")";
    throw py::value_error(s.str());
  }
  return KDL::Frame(KDL::Rotation(d[0], d[1], d[2], d[4], d[5], d[6], d[8], d[9], d[10]),
                    KDL::Vector(d[3], d[7], d[11]));
}

KDL::Frame frameArg(const py::object& obj, const char* what)
{
  Array a = Array::ensure(obj);
  if (!a)
    throw py::value_error(std::string(what) + " must be a 4x4 array of numbers");
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw py::value_error(std::string(what) + " must be a 4x4 homogeneous transform, got shape " + shapeOf(a));
  return toFrame(a.data(), what);
}

// (N, 4, 4) poses.
std::vector<KDL::Frame> framesArg(const py::object& obj, const char* what)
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

void jointsFrom(const double* d, JointVector* q, const char* what, py::ssize_t index = -1)
{
  for (int i = 0; i < kNumJoints; ++i)
  {
    if (!std::isfinite(d[i]))
      throw py::value_error(argName(what, index) + " contains NaN or infinity");
    (*q)[i] = d[i];
  }
}

JointVector jointsArg(const py::object& obj, const char* what)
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

Array frameOut(const KDL::Frame& f, double* out = nullptr)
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

Array jointsOut(const JointVector& q)
{
  Array a(kNumJoints);
  std::copy(q.begin(), q.end(), a.mutable_data());
  return a;
}

Config configArg(int c)
{
  if (c < 0 || c >= kNumConfigs)
    throw py::value_error("config must be 0..3 (front_elbow_up, front_elbow_down, back_elbow_up, back_elbow_down)");
  return static_cast<Config>(c);
}

std::unique_ptr<JointVector> optionalJoints(const py::object& obj, const char* what)
{
  if (obj.is_none())
    return nullptr;
  return std::make_unique<JointVector>(jointsArg(obj, what));
}

KDL::JntArray toJnt(const JointVector& q)
{
  KDL::JntArray j(kNumJoints);
  for (int i = 0; i < kNumJoints; ++i)
    j(i) = q[i];
  return j;
}

double nowNs()
{
  return static_cast<double>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

// Times solve(i) for i < n without the GIL: (mean ns per call of the best of `repeats` whole
// loops, ns of each call timed alone). solve returns a value that is summed into a sink so the
// optimiser cannot drop the work.
template <class Solve>
py::tuple timeSolves(py::ssize_t n, int repeats, Solve solve)
{
  py::array_t<double> each(n);
  double* e = each.mutable_data();
  double best_total = 1e300;
  volatile double sink = 0.0;
  {
    py::gil_scoped_release release;
    for (int r = 0; r < std::max(1, repeats); ++r)
    {
      const double t0 = nowNs();
      for (py::ssize_t i = 0; i < n; ++i)
        sink = sink + solve(i);
      best_total = std::min(best_total, nowNs() - t0);
    }
    for (py::ssize_t i = 0; i < n; ++i)
    {
      const double t0 = nowNs();
      const double v = solve(i);
      e[i] = nowNs() - t0;
      sink = sink + v;
    }
  }
  return py::make_tuple(best_total / std::max<py::ssize_t>(1, n), each);
}

}  // namespace

PYBIND11_MODULE(_core, m)
{
  m.doc() = "C++ closed-form youBot arm kinematics on Orocos KDL (use the rats_ik package API)";

  py::class_<rats_ik::ArmParams>(m, "ArmParams")
      .def(py::init<>())
      .def_readwrite("base_z", &rats_ik::ArmParams::base_z)
      .def_readwrite("j2_x", &rats_ik::ArmParams::j2_x)
      .def_readwrite("j2_z", &rats_ik::ArmParams::j2_z)
      .def_readwrite("a2", &rats_ik::ArmParams::a2)
      .def_readwrite("a3", &rats_ik::ArmParams::a3)
      .def_readwrite("d5", &rats_ik::ArmParams::d5)
      .def_readwrite("tool_z", &rats_ik::ArmParams::tool_z)
      .def_readwrite("candle", &rats_ik::ArmParams::candle)
      .def_readwrite("sign", &rats_ik::ArmParams::sign)
      .def_readwrite("lower", &rats_ik::ArmParams::lower)
      .def_readwrite("upper", &rats_ik::ArmParams::upper)
      .def_readwrite("limit_tolerance", &rats_ik::ArmParams::limit_tolerance)
      .def("validate", [](const rats_ik::ArmParams& p) {
        try { p.validate(); } catch (const std::invalid_argument& e) { throw py::value_error(e.what()); }
      });

  // the names come from the core, so Python and C++ cannot disagree on the order
  py::tuple config_names(kNumConfigs);
  for (int c = 0; c < kNumConfigs; ++c)
    config_names[c] = rats_ik::configName(static_cast<Config>(c));
  m.attr("CONFIG_NAMES") = config_names;
  const int num_statuses = static_cast<int>(Status::UnreachableOrientation) + 1;
  py::tuple status_names(num_statuses);
  for (int s = 0; s < num_statuses; ++s)
    status_names[s] = rats_ik::statusName(static_cast<Status>(s));
  m.attr("STATUS_NAMES") = status_names;
  m.def("status_message", [](int s) { return std::string(rats_ik::statusMessage(static_cast<Status>(s))); });

  py::class_<YoubotKinematics>(m, "Kinematics")
      .def(py::init([](const rats_ik::ArmParams& p) {
             try { return YoubotKinematics(p); }
             catch (const std::invalid_argument& e) { throw py::value_error(e.what()); }
           }),
           py::arg("params") = rats_ik::ArmParams())
      .def_property_readonly("params", &YoubotKinematics::params)
      .def("fk", [](const YoubotKinematics& k, const py::object& q) { return frameOut(k.fk(jointsArg(q, "q"))); },
           py::arg("q"))
      .def("fk_batch",
           [](const YoubotKinematics& k, const py::object& obj) {
             Array a = Array::ensure(obj);
             if (!a || a.ndim() != 2 || a.shape(1) != kNumJoints)
               throw py::value_error("q must have shape (N, 5), got " + (a ? shapeOf(a) : std::string("no array")));
             const py::ssize_t n = a.shape(0);
             Array out({ n, py::ssize_t(4), py::ssize_t(4) });
             JointVector q;
             for (py::ssize_t i = 0; i < n; ++i)
             {
               jointsFrom(a.data() + kNumJoints * i, &q, "q", i);
               frameOut(k.fk(q), out.mutable_data() + 16 * i);
             }
             return out;
           },
           py::arg("q"))
      .def("ik",
           [](const YoubotKinematics& k, const py::object& T, int config, const py::object& q_current) {
             const KDL::Frame f = frameArg(T, "pose");
             auto cur = optionalJoints(q_current, "q_current");
             JointVector q;
             const Status s = k.ik(f, configArg(config), &q, cur.get());
             return py::make_tuple(static_cast<int>(s), s == Status::Ok ? py::object(jointsOut(q)) : py::object(py::none()));
           },
           py::arg("pose"), py::arg("config"), py::arg("q_current") = py::none())
      .def("ik_all",
           [](const YoubotKinematics& k, const py::object& T, const py::object& q_current) {
             const KDL::Frame f = frameArg(T, "pose");
             auto cur = optionalJoints(q_current, "q_current");
             std::array<rats_ik::IkSolution, kNumConfigs> sols;
             k.ikAll(f, &sols, cur.get());
             py::list out;
             for (const auto& s : sols)
               out.append(py::make_tuple(static_cast<int>(s.status),
                                         s.status == Status::Ok ? py::object(jointsOut(s.q)) : py::object(py::none())));
             return out;
           },
           py::arg("pose"), py::arg("q_current") = py::none())
      .def("ik_batch",
           [](const YoubotKinematics& k, const py::object& Ts, int config) {
             const auto frames = framesArg(Ts, "poses");
             const Config c = configArg(config);
             const py::ssize_t n = frames.size();
             Array q({ n, py::ssize_t(kNumJoints) });
             py::array_t<int> status(n);
             double* qd = q.mutable_data();
             int* sd = status.mutable_data();
             {
               py::gil_scoped_release release;
               JointVector sol;
               for (py::ssize_t i = 0; i < n; ++i)
               {
                 const Status s = k.ik(frames[i], c, &sol);
                 sd[i] = static_cast<int>(s);
                 for (int j = 0; j < kNumJoints; ++j)
                   qd[kNumJoints * i + j] = s == Status::Ok ? sol[j] : std::nan("");
               }
             }
             return py::make_tuple(q, status);
           },
           py::arg("poses"), py::arg("config"))
      .def("ik_all_batch",
           [](const YoubotKinematics& k, const py::object& Ts) {
             const auto frames = framesArg(Ts, "poses");
             const py::ssize_t n = frames.size();
             Array q({ n, py::ssize_t(kNumConfigs), py::ssize_t(kNumJoints) });
             py::array_t<int> status({ n, py::ssize_t(kNumConfigs) });
             double* qd = q.mutable_data();
             int* sd = status.mutable_data();
             {
               py::gil_scoped_release release;
               std::array<rats_ik::IkSolution, kNumConfigs> sols;
               for (py::ssize_t i = 0; i < n; ++i)
               {
                 k.ikAll(frames[i], &sols);
                 for (int c = 0; c < kNumConfigs; ++c)
                 {
                   sd[kNumConfigs * i + c] = static_cast<int>(sols[c].status);
                   for (int j = 0; j < kNumJoints; ++j)
                     qd[(kNumConfigs * i + c) * kNumJoints + j] = sols[c].status == Status::Ok ? sols[c].q[j] : std::nan("");
                 }
               }
             }
             return py::make_tuple(q, status);
           },
           py::arg("poses"))
      .def("project",
           [](const YoubotKinematics& k, const py::object& T, const py::object& q_current) {
             const KDL::Frame f = frameArg(T, "pose");
             auto cur = optionalJoints(q_current, "q_current");
             KDL::Frame p;
             const Status s = k.project(f, &p, cur.get());
             return py::make_tuple(static_cast<int>(s), s == Status::Ok ? py::object(frameOut(p)) : py::object(py::none()));
           },
           py::arg("pose"), py::arg("q_current") = py::none())
      .def("config_of", [](const YoubotKinematics& k, const py::object& q) { return static_cast<int>(k.configOf(jointsArg(q, "q"))); },
           py::arg("q"))
      .def("within_limits",
           [](const YoubotKinematics& k, const py::object& q, double tol) { return k.withinLimits(jointsArg(q, "q"), tol); },
           py::arg("q"), py::arg("tolerance") = 0.0)
      .def("linear_path",
           [](const YoubotKinematics&, const py::object& a, const py::object& b, double step, double angle_step) {
             const KDL::Frame f0 = frameArg(a, "T_from"), f1 = frameArg(b, "T_to");
             std::vector<KDL::Frame> path;
             try { path = rats_ik::linearPath(f0, f1, step, angle_step); }
             catch (const std::invalid_argument& e) { throw py::value_error(e.what()); }
             Array out({ py::ssize_t(path.size()), py::ssize_t(4), py::ssize_t(4) });
             for (size_t i = 0; i < path.size(); ++i)
               frameOut(path[i], out.mutable_data() + 16 * i);
             return out;
           },
           py::arg("T_from"), py::arg("T_to"), py::arg("step") = 0.005, py::arg("angle_step") = 0.05)
      .def("plan",
           [](const YoubotKinematics& k, const py::object& q_start, const py::object& Ts, bool symmetric_gripper) {
             const JointVector q0 = jointsArg(q_start, "q_start");
             const auto frames = framesArg(Ts, "poses");
             const rats_ik::PlanResult r = rats_ik::plan(k, q0, frames, symmetric_gripper);
             py::dict d;
             d["ok"] = r.ok;
             d["failed_index"] = r.failed_index;
             d["failed_status"] = static_cast<int>(r.failed_status);
             d["cost"] = r.cost;
             Array q({ py::ssize_t(r.q.size()), py::ssize_t(kNumJoints) });
             for (size_t i = 0; i < r.q.size(); ++i)
               std::copy(r.q[i].begin(), r.q[i].end(), q.mutable_data() + kNumJoints * i);
             d["q"] = q;
             py::list configs;
             for (Config c : r.configs)
               configs.append(static_cast<int>(c));
             d["configs"] = configs;
             py::list flipped;
             for (bool f : r.flipped)
               flipped.append(f);
             d["flipped"] = flipped;
             return d;
           },
           py::arg("q_start"), py::arg("poses"), py::arg("symmetric_gripper") = false)
      // ---- timing entry points for bench/ik_bench.py (C++ loops, no Python in the timed part) ----
      .def("time_ik",
           [](const YoubotKinematics& k, const py::object& Ts, int config, int repeats) {
             const auto frames = framesArg(Ts, "poses");
             const Config c = configArg(config);
             JointVector q;
             return timeSolves(frames.size(), repeats, [&](py::ssize_t i) {
               k.ik(frames[i], c, &q);
               return q[0];
             });
           },
           py::arg("poses"), py::arg("config"), py::arg("repeats") = 5,
           "(mean ns per solve of the best batch loop, per-solve ns array)")
      .def("time_ik_all",
           [](const YoubotKinematics& k, const py::object& Ts, int repeats) {
             const auto frames = framesArg(Ts, "poses");
             std::array<rats_ik::IkSolution, kNumConfigs> sols;
             return timeSolves(frames.size(), repeats, [&](py::ssize_t i) {
               k.ikAll(frames[i], &sols);
               return sols[0].q[0];
             });
           },
           py::arg("poses"), py::arg("repeats") = 5,
           "all four configurations per pose: (mean ns per pose of the best batch loop, per-pose ns array)")
      .def("kdl_ik_batch",
           [](const YoubotKinematics& k, const py::object& Ts, const std::string& solver, const py::object& seed,
              int max_iter, double eps) {
             const auto frames = framesArg(Ts, "poses");
             const JointVector q0 = jointsArg(seed, "seed");
             if (solver != "nr_jl" && solver != "lma")
               throw py::value_error("solver must be 'nr_jl' or 'lma'");
             const py::ssize_t n = frames.size();
             Array q({ n, py::ssize_t(kNumJoints) });
             py::array_t<int> rc(n);
             py::array_t<double> each(n);
             {
               py::gil_scoped_release release;
               const KDL::Chain chain = k.chain();
               KDL::JntArray lo(kNumJoints), hi(kNumJoints);
               for (int j = 0; j < kNumJoints; ++j)
               {
                 lo(j) = k.params().lower[j];
                 hi(j) = k.params().upper[j];
               }
               KDL::ChainFkSolverPos_recursive fk(chain);
               KDL::ChainIkSolverVel_pinv vel(chain);
               KDL::ChainIkSolverPos_NR_JL nr(chain, lo, hi, fk, vel, max_iter, eps);
               KDL::ChainIkSolverPos_LMA lma(chain, eps, max_iter);
               KDL::ChainIkSolverPos* ik = solver == "lma" ? static_cast<KDL::ChainIkSolverPos*>(&lma) : &nr;
               const KDL::JntArray init = toJnt(q0);
               KDL::JntArray out(kNumJoints);
               for (py::ssize_t i = 0; i < n; ++i)
               {
                 const double t0 = nowNs();
                 rc.mutable_data()[i] = ik->CartToJnt(init, frames[i], out);
                 each.mutable_data()[i] = nowNs() - t0;
                 for (int j = 0; j < kNumJoints; ++j)
                   q.mutable_data()[kNumJoints * i + j] = out(j);
               }
             }
             return py::make_tuple(q, rc, each);
           },
           py::arg("poses"), py::arg("solver"), py::arg("seed"), py::arg("max_iter") = 100, py::arg("eps") = 1e-6,
           "KDL's numeric solvers over a batch: (q (N,5), return codes (N,), per-solve ns (N,))");
}
