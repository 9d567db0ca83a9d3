// pybind11 module rats_ik._core: the C++ kinematics core for Python. Every input is checked
// (rats_ik_args.h: shape, NaN/inf, orthonormal rotation) and a bad one raises ValueError with a
// message, so the core itself can assume proper rigid transforms. The Python API lives in
// rats_ik/__init__.py; the benchmark's timing loops are the separate module rats_ik._bench.
#include <algorithm>
#include <string>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "rats_ik/youbot_kinematics.h"
#include "rats_ik_args.h"

namespace py = pybind11;
using rats_ik::Config;
using rats_ik::JointVector;
using rats_ik::kNumConfigs;
using rats_ik::kNumJoints;
using rats_ik::Status;
using rats_ik::YoubotKinematics;
using namespace rats_ik_py;

namespace
{
// Runs f(); the core's std::invalid_argument (a bad parameter) becomes Python's ValueError.
template <class F>
auto valueErrors(F&& f) -> decltype(f())
{
  try
  {
    return f();
  }
  catch (const std::invalid_argument& e)
  {
    throw py::value_error(e.what());
  }
}

// (status, value()) when the status is Ok, else (status, None): value() is only read on success.
template <class Value>
py::tuple statusAnd(Status s, Value value)
{
  return py::make_tuple(static_cast<int>(s), s == Status::Ok ? py::object(value()) : py::object(py::none()));
}

void bindArmParams(py::module_& m)
{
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
      .def("validate", [](const rats_ik::ArmParams& p) { valueErrors([&] { p.validate(); }); });
}

// The names come from the core, so Python and C++ cannot disagree on the order.
void bindNames(py::module_& m)
{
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
}

// ---- the Kinematics methods ------------------------------------------------------------------

Array fkBatch(const YoubotKinematics& k, const py::object& obj)
{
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
}

py::tuple ikOne(const YoubotKinematics& k, const py::object& T, int config, const py::object& q_current)
{
  const KDL::Frame f = frameArg(T, "pose");
  auto cur = optionalJoints(q_current, "q_current");
  JointVector q;
  const Status s = k.ik(f, configArg(config), &q, cur.get());
  return statusAnd(s, [&] { return jointsOut(q); });
}

py::list ikAll(const YoubotKinematics& k, const py::object& T, const py::object& q_current)
{
  const KDL::Frame f = frameArg(T, "pose");
  auto cur = optionalJoints(q_current, "q_current");
  std::array<rats_ik::IkSolution, kNumConfigs> sols;
  k.ikAll(f, &sols, cur.get());
  py::list out;
  for (const auto& s : sols)
    out.append(statusAnd(s.status, [&] { return jointsOut(s.q); }));
  return out;
}

// (q (N, 5), status (N,)); a pose without a solution in that configuration has NaN joints.
py::tuple ikBatch(const YoubotKinematics& k, const py::object& Ts, int config)
{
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
}

// (q (N, 4, 5), status (N, 4)): every configuration of every pose, NaN joints where none.
py::tuple ikAllBatch(const YoubotKinematics& k, const py::object& Ts)
{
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
}

py::tuple project(const YoubotKinematics& k, const py::object& T, const py::object& q_current)
{
  const KDL::Frame f = frameArg(T, "pose");
  auto cur = optionalJoints(q_current, "q_current");
  KDL::Frame p;
  const Status s = k.project(f, &p, cur.get());
  return statusAnd(s, [&] { return frameOut(p); });
}

Array linearPath(const YoubotKinematics&, const py::object& a, const py::object& b, double step, double angle_step)
{
  const KDL::Frame f0 = frameArg(a, "T_from"), f1 = frameArg(b, "T_to");
  const std::vector<KDL::Frame> path = valueErrors([&] { return rats_ik::linearPath(f0, f1, step, angle_step); });
  Array out({ py::ssize_t(path.size()), py::ssize_t(4), py::ssize_t(4) });
  for (size_t i = 0; i < path.size(); ++i)
    frameOut(path[i], out.mutable_data() + 16 * i);
  return out;
}

// A PlanResult as the dict rats_ik.plan documents.
py::dict planDict(const rats_ik::PlanResult& r)
{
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
}

py::dict plan(const YoubotKinematics& k, const py::object& q_start, const py::object& Ts, bool symmetric_gripper)
{
  const JointVector q0 = jointsArg(q_start, "q_start");
  const auto frames = framesArg(Ts, "poses");
  return planDict(rats_ik::plan(k, q0, frames, symmetric_gripper));
}

// ---- the Kinematics class, by group of methods -----------------------------------------------
using KinematicsClass = py::class_<YoubotKinematics>;

void bindForward(KinematicsClass& c)
{
  c.def(
       "fk", [](const YoubotKinematics& k, const py::object& q) { return frameOut(k.fk(jointsArg(q, "q"))); },
       py::arg("q"))
      .def("fk_batch", &fkBatch, py::arg("q"));
}

void bindInverse(KinematicsClass& c)
{
  c.def("ik", &ikOne, py::arg("pose"), py::arg("config"), py::arg("q_current") = py::none())
      .def("ik_all", &ikAll, py::arg("pose"), py::arg("q_current") = py::none())
      .def("ik_batch", &ikBatch, py::arg("poses"), py::arg("config"))
      .def("ik_all_batch", &ikAllBatch, py::arg("poses"));
}

void bindQueries(KinematicsClass& c)
{
  c.def("project", &project, py::arg("pose"), py::arg("q_current") = py::none())
      .def(
          "config_of",
          [](const YoubotKinematics& k, const py::object& q) {
            return static_cast<int>(k.configOf(jointsArg(q, "q")));
          },
          py::arg("q"))
      .def(
          "within_limits",
          [](const YoubotKinematics& k, const py::object& q, double tol) {
            return k.withinLimits(jointsArg(q, "q"), tol);
          },
          py::arg("q"), py::arg("tolerance") = 0.0);
}

void bindPaths(KinematicsClass& c)
{
  c.def("linear_path", &linearPath, py::arg("T_from"), py::arg("T_to"), py::arg("step") = 0.005,
        py::arg("angle_step") = 0.05)
      .def("plan", &plan, py::arg("q_start"), py::arg("poses"), py::arg("symmetric_gripper") = false);
}

void bindKinematics(py::module_& m)
{
  KinematicsClass c(m, "Kinematics");
  c.def(py::init([](const rats_ik::ArmParams& p) { return valueErrors([&] { return YoubotKinematics(p); }); }),
        py::arg("params") = rats_ik::ArmParams())
      .def_property_readonly("params", &YoubotKinematics::params);
  bindForward(c);
  bindInverse(c);
  bindQueries(c);
  bindPaths(c);
}

}  // namespace

PYBIND11_MODULE(_core, m)
{
  m.doc() = "C++ closed-form youBot arm kinematics on Orocos KDL (use the rats_ik package API)";
  bindArmParams(m);
  bindNames(m);
  bindKinematics(m);
}
