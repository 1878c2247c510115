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

// Convert to a finite float64 array of exactly (rows, cols) (cols = 0 for a vector).
inline py::array_t<double, py::array::c_style | py::array::forcecast> as_array(
    const char* name, const py::handle& obj, py::ssize_t rows, py::ssize_t cols = 0) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  } catch (const py::error_already_set&) {
  }
  if (!a) throw py::type_error(std::string(name) + " must be an array of numbers");
  const bool ok = cols == 0 ? (a.ndim() == 1 && a.shape(0) == rows)
                            : (a.ndim() == 2 && a.shape(0) == rows && a.shape(1) == cols);
  if (!ok) {
    std::ostringstream os;
    os << name << " must have shape (" << rows << (cols == 0 ? ",)" : ", " + std::to_string(cols) + ")")
       << ", got " << shape_str(a);
    throw py::value_error(os.str());
  }
  const double* p = a.data();
  for (py::ssize_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(p[i])) throw py::value_error(std::string(name) + " must be finite");
  }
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
