// Bindings of quaternion.hpp: every function over stacks, one quaternion
// [w, x, y, z] (or one 3-vector) a row. The Python layer (qdmp/quat.py)
// broadcasts single values to stacks and checks shapes.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include "qdmp/lie/quaternion.hpp"

namespace py = pybind11;
using namespace qdmp;

namespace {

using QuatRows = Eigen::Ref<const QuatStack>;
using Vec3Rows = Eigen::Ref<const Vec3Stack>;
using RowMajorX = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

void same_rows(Eigen::Index a, Eigen::Index b, const char* argument) {
  if (a != b) fail(argument, "must have as many rows as the first argument");
}

// Applies f row by row to stacks of equal length.
template <class Out, class F>
Out rowwise(Eigen::Index n, F&& f) {
  Out out(n, Out::ColsAtCompileTime);
  for (Eigen::Index k = 0; k < n; ++k) out.row(k) = f(k).transpose();
  return out;
}

Quat row4(const QuatRows& q, Eigen::Index k) { return q.row(k).transpose(); }
Vec3 row3(const Vec3Rows& v, Eigen::Index k) { return v.row(k).transpose(); }

}  // namespace

void bind_quat(py::module_& m) {
  py::module_ q = m.def_submodule("quat", "Quaternion maths over stacks of rows");
  q.def("mul", [](const QuatRows& a, const QuatRows& b) {
    same_rows(a.rows(), b.rows(), "b");
    return rowwise<QuatStack>(a.rows(), [&](Eigen::Index k) { return quat::mul(row4(a, k), row4(b, k)); });
  }, py::arg("a"), py::arg("b"));
  q.def("same_hemisphere", [](const QuatRows& a, const QuatRows& reference) {
    same_rows(a.rows(), reference.rows(), "reference");
    return rowwise<QuatStack>(a.rows(), [&](Eigen::Index k) {
      return quat::same_hemisphere(row4(a, k), row4(reference, reference.rows() == 1 ? 0 : k));
    });
  }, py::arg("q"), py::arg("reference"));
  q.def("conj", [](const QuatRows& a) {
    return rowwise<QuatStack>(a.rows(), [&](Eigen::Index k) { return quat::conj(row4(a, k)); });
  }, py::arg("q"));
  q.def("log", [](const QuatRows& a) {
    return rowwise<Vec3Stack>(a.rows(), [&](Eigen::Index k) { return quat::log(row4(a, k)); });
  }, py::arg("q"));
  q.def("exp", [](const Vec3Rows& v) {
    return rowwise<QuatStack>(v.rows(), [&](Eigen::Index k) { return quat::exp(row3(v, k)); });
  }, py::arg("v"));
  q.def("error", [](const QuatRows& goal, const QuatRows& a) {
    same_rows(goal.rows(), a.rows(), "q");
    return rowwise<Vec3Stack>(a.rows(), [&](Eigen::Index k) { return quat::error(row4(goal, k), row4(a, k)); });
  }, py::arg("q_goal"), py::arg("q"));
  q.def("from_error", [](const QuatRows& goal, const Vec3Rows& e) {
    same_rows(goal.rows(), e.rows(), "e");
    return rowwise<QuatStack>(e.rows(), [&](Eigen::Index k) { return quat::from_error(row4(goal, k), row3(e, k)); });
  }, py::arg("q_goal"), py::arg("e"));
  q.def("integrate", [](const QuatRows& a, const Vec3Rows& omega, double dt) {
    same_rows(a.rows(), omega.rows(), "omega");
    return rowwise<QuatStack>(a.rows(), [&](Eigen::Index k) { return quat::integrate(row4(a, k), row3(omega, k), dt); });
  }, py::arg("q"), py::arg("omega"), py::arg("dt"));
  q.def("dq_dlog", [](const QuatRows& a) {
    RowMajorX out(a.rows(), 12);
    for (Eigen::Index k = 0; k < a.rows(); ++k) {
      const Eigen::Matrix<double, 4, 3, Eigen::RowMajor> J = quat::dq_dlog(row4(a, k));
      out.row(k) = Eigen::Map<const Eigen::Matrix<double, 1, 12>>(J.data());
    }
    return out;
  }, py::arg("q"));
  q.def("dlog_dq", [](const QuatRows& a) {
    RowMajorX out(a.rows(), 12);
    for (Eigen::Index k = 0; k < a.rows(); ++k) {
      const Eigen::Matrix<double, 3, 4, Eigen::RowMajor> J = quat::dlog_dq(row4(a, k));
      out.row(k) = Eigen::Map<const Eigen::Matrix<double, 1, 12>>(J.data());
    }
    return out;
  }, py::arg("q"));
  q.def("edot_from_omega", [](const QuatRows& goal, const QuatRows& a, const Vec3Rows& omega) {
    same_rows(goal.rows(), a.rows(), "q");
    same_rows(goal.rows(), omega.rows(), "omega");
    return rowwise<Vec3Stack>(a.rows(), [&](Eigen::Index k) {
      return quat::edot_from_omega(row4(goal, k), row4(a, k), row3(omega, k));
    });
  }, py::arg("q_goal"), py::arg("q"), py::arg("omega"));
  q.def("omega_from_edot", [](const Vec3Rows& e, const Vec3Rows& edot) {
    same_rows(e.rows(), edot.rows(), "edot");
    return rowwise<Vec3Stack>(e.rows(), [&](Eigen::Index k) { return quat::omega_from_edot(row3(e, k), row3(edot, k)); });
  }, py::arg("e"), py::arg("edot"));
  q.def("qdot_from_edot", [](const QuatRows& goal, const QuatRows& a, const Vec3Rows& edot) {
    same_rows(goal.rows(), a.rows(), "q");
    same_rows(goal.rows(), edot.rows(), "edot");
    return rowwise<QuatStack>(a.rows(), [&](Eigen::Index k) {
      return quat::qdot_from_edot(row4(goal, k), row4(a, k), row3(edot, k));
    });
  }, py::arg("q_goal"), py::arg("q"), py::arg("edot"));
  q.def("edot_from_qdot", [](const QuatRows& goal, const QuatRows& a, const QuatRows& qdot) {
    same_rows(goal.rows(), a.rows(), "q");
    same_rows(goal.rows(), qdot.rows(), "qdot");
    return rowwise<Vec3Stack>(a.rows(), [&](Eigen::Index k) {
      return quat::edot_from_qdot(row4(goal, k), row4(a, k), row4(qdot, k));
    });
  }, py::arg("q_goal"), py::arg("q"), py::arg("qdot"));
  q.def("domega_from_eddot", [](const Vec3Rows& e, const Vec3Rows& edot, const Vec3Rows& eddot) {
    same_rows(e.rows(), edot.rows(), "edot");
    same_rows(e.rows(), eddot.rows(), "eddot");
    return rowwise<Vec3Stack>(e.rows(), [&](Eigen::Index k) {
      return quat::domega_from_eddot(row3(e, k), row3(edot, k), row3(eddot, k));
    });
  }, py::arg("e"), py::arg("edot"), py::arg("eddot"));
  q.def("eddot_from_domega", [](const Vec3Rows& e, const Vec3Rows& edot, const Vec3Rows& domega) {
    same_rows(e.rows(), edot.rows(), "edot");
    same_rows(e.rows(), domega.rows(), "domega");
    return rowwise<Vec3Stack>(e.rows(), [&](Eigen::Index k) {
      return quat::eddot_from_domega(row3(e, k), row3(edot, k), row3(domega, k));
    });
  }, py::arg("e"), py::arg("edot"), py::arg("domega"));
  q.def("make_continuous", [](const QuatRows& a) {
    QuatStack out = a;
    quat::make_continuous(out);
    return out;
  }, py::arg("q"));
  q.attr("UNIT_NORM_TOLERANCE") = kUnitNormTolerance;
}
