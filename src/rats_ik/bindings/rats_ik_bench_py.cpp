// pybind11 module rats_ik._bench: the timing entry points of bench/ik_bench.py (C++ loops, no
// Python in the timed part), apart from the kinematics API in rats_ik._core. Each takes the
// kinematics object of a rats_ik.YoubotArm (``arm._k``, a rats_ik._core.YoubotKinematics).
#include <algorithm>
#include <array>
#include <chrono>
#include <string>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>

#include "rats_ik/youbot_kinematics.h"
#include "rats_ik_args.h"

namespace py = pybind11;
using rats_ik::Config;
using rats_ik::JointVector;
using rats_ik::kNumConfigs;
using rats_ik::kNumJoints;
using rats_ik::YoubotKinematics;
using namespace rats_ik_py;

namespace
{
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
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
          .count());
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

// KDL's numeric solver ("nr_jl" or "lma") over the poses Ts, each solve seeded with seed:
// (q (N, 5), return codes (N,), per-solve ns (N,)).
py::tuple kdlIkBatch(const YoubotKinematics& k, const py::object& Ts, const std::string& solver, const py::object& seed,
                     int max_iter, double eps)
{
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
}

}  // namespace

PYBIND11_MODULE(_bench, m)
{
  m.doc() = "timing loops of rats_ik for bench/ik_bench.py (takes rats_ik._core.YoubotKinematics)";
  py::module_::import("rats_ik._core");  // registers YoubotKinematics, the type every entry takes
  m.def(
      "time_ik",
      [](const YoubotKinematics& k, const py::object& Ts, int config, int repeats) {
        const auto frames = framesArg(Ts, "poses");
        const Config c = configArg(config);
        JointVector q;
        return timeSolves(frames.size(), repeats, [&](py::ssize_t i) {
          k.ik(frames[i], c, &q);
          return q[0];
        });
      },
      py::arg("kinematics"), py::arg("poses"), py::arg("config"), py::arg("repeats") = 5,
      "(mean ns per solve of the best batch loop, per-solve ns array)");
  m.def(
      "time_ik_all",
      [](const YoubotKinematics& k, const py::object& Ts, int repeats) {
        const auto frames = framesArg(Ts, "poses");
        std::array<rats_ik::IkSolution, kNumConfigs> sols;
        return timeSolves(frames.size(), repeats, [&](py::ssize_t i) {
          k.ikAll(frames[i], &sols);
          return sols[0].q[0];
        });
      },
      py::arg("kinematics"), py::arg("poses"), py::arg("repeats") = 5,
      "all four configurations per pose: (mean ns per pose of the best batch loop, per-pose ns array)");
  m.def("kdl_ik_batch", &kdlIkBatch, py::arg("kinematics"), py::arg("poses"), py::arg("solver"), py::arg("seed"),
        py::arg("max_iter") = 100, py::arg("eps") = 1e-6,
        "KDL's numeric solvers over a batch: (q (N,5), return codes (N,), per-solve ns (N,))");
}
