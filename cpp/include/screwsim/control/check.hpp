// Argument checks shared by the control laws' constructors. Every failure throws
// std::invalid_argument (Python: ValueError) whose message starts with the parameter's full
// name, e.g. "impedance.m_o[2] must be finite and > 0, got -1".
#pragma once

#include <string>

#include "screwsim/notation.hpp"

namespace screwsim::check {

// Shortest round-trip text of a double ("-1", "0.5", "nan", "inf").
std::string fmt(double v);

void finite(const std::string& name, double v);
void non_negative(const std::string& name, double v);  // finite and >= 0
void positive(const std::string& name, double v);      // finite and > 0

template <typename Derived>
void finite(const std::string& name, const Eigen::MatrixBase<Derived>& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) finite(name + "[" + std::to_string(i) + "]", v.derived().data()[i]);
}
template <typename Derived>
void non_negative(const std::string& name, const Eigen::MatrixBase<Derived>& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) non_negative(name + "[" + std::to_string(i) + "]", v[i]);
}
template <typename Derived>
void positive(const std::string& name, const Eigen::MatrixBase<Derived>& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) positive(name + "[" + std::to_string(i) + "]", v[i]);
}
// A proper rotation: finite, R^T R = I within 1e-9, det = +1.
void rotation(const std::string& name, const Matrix3& R);

}  // namespace screwsim::check
