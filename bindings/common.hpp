// Helpers shared by the binding files: defensive argument conversion with exact messages.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cmath>
#include <sstream>
#include <string>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

namespace screwsim::bind {

namespace py = pybind11;

inline std::string shape_str(const py::array& a) {
  std::ostringstream os;
  os << "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) os << (i ? ", " : "") << a.shape(i);
  os << (a.ndim() == 1 ? ",)" : ")");
  return os.str();
}

// Whether p[0..n) are all finite: x * 0 is 0 for a finite x and NaN for an infinity or a NaN,
// and a NaN stays in a sum. Two running sums, no branch, the count read once: a batch call
// checks ~20 values per wrench (`i < a.size()` recomputed the array's size each time).
inline bool all_finite(const double* p, py::ssize_t n) {
  double s0 = 0.0, s1 = 0.0;
  py::ssize_t i = 0;
  for (; i + 1 < n; i += 2) {
    s0 += p[i] * 0.0;
    s1 += p[i + 1] * 0.0;
  }
  if (i < n) s0 += p[i] * 0.0;
  return s0 + s1 == 0.0;
}

using ArrayD = py::array_t<double, py::array::c_style | py::array::forcecast>;

// An ArrayD holding nothing (a default-constructed array_t makes an empty numpy array).
inline ArrayD null_array() { return py::reinterpret_steal<ArrayD>(py::handle()); }

// obj as a C-contiguous float64 array (converted only where it is not one already), or a
// TypeError naming it.
inline ArrayD to_array(const char* name, const py::handle& obj) {
  ArrayD a = null_array();
  try {
    a = ArrayD::ensure(obj);
  } catch (const py::error_already_set&) {
  }
  if (!a) throw py::type_error(std::string(name) + " must be an array of numbers");
  return a;
}

// Convert to a finite float64 array of exactly (rows, cols) (cols = 0 for a vector).
inline ArrayD as_array(const char* name, const py::handle& obj, py::ssize_t rows,
                       py::ssize_t cols = 0) {
  ArrayD a = to_array(name, obj);
  const bool ok = cols == 0 ? (a.ndim() == 1 && a.shape(0) == rows)
                            : (a.ndim() == 2 && a.shape(0) == rows && a.shape(1) == cols);
  if (!ok) {
    std::ostringstream os;
    os << name << " must have shape (" << rows << (cols == 0 ? ",)" : ", " + std::to_string(cols) + ")")
       << ", got " << shape_str(a);
    throw py::value_error(os.str());
  }
  if (!all_finite(a.data(), a.size())) throw py::value_error(std::string(name) + " must be finite");
  return a;
}

template <int N>
Eigen::Matrix<double, N, 1> as_vec(const char* name, const py::handle& obj) {
  auto a = as_array(name, obj, N);
  return Eigen::Map<const Eigen::Matrix<double, N, 1>>(a.data());
}

template <int R, int C>
Eigen::Matrix<double, R, C> as_mat(const char* name, const py::handle& obj) {
  auto a = as_array(name, obj, R, C);
  return Eigen::Map<const Eigen::Matrix<double, R, C, Eigen::RowMajor>>(a.data());
}

inline double as_finite(const char* name, double v) {
  if (!std::isfinite(v)) throw py::value_error(std::string(name) + " must be finite, got " + std::to_string(v));
  return v;
}

// Raw pointers behind mujoco.MjModel / mujoco.MjData (their `_address` attribute).
inline const mjModel* model_ptr(const py::handle& model) {
  if (!py::hasattr(model, "_address")) throw py::type_error("model must be a mujoco.MjModel");
  return reinterpret_cast<const mjModel*>(model.attr("_address").cast<std::uintptr_t>());
}
inline mjData* data_ptr(const py::handle& data) {
  if (!py::hasattr(data, "_address")) throw py::type_error("data must be a mujoco.MjData");
  return reinterpret_cast<mjData*>(data.attr("_address").cast<std::uintptr_t>());
}

void bind_sim(py::module_& m);
void bind_control(py::module_& m);
void bind_thread(py::module_& m);

}  // namespace screwsim::bind
