#include "screwsim/control/check.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace screwsim::check {

std::string fmt(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  if (v == std::floor(v) && std::abs(v) < 1e15) {  // integers without an exponent: "20000"
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

void finite(const std::string& name, double v) {
  if (!std::isfinite(v)) throw std::invalid_argument(name + " must be finite, got " + fmt(v));
}

void non_negative(const std::string& name, double v) {
  if (!std::isfinite(v) || v < 0.0) throw std::invalid_argument(name + " must be finite and >= 0, got " + fmt(v));
}

void positive(const std::string& name, double v) {
  if (!std::isfinite(v) || v <= 0.0) throw std::invalid_argument(name + " must be finite and > 0, got " + fmt(v));
}

void rotation(const std::string& name, const Matrix3& R) {
  if (!R.allFinite() || (R.transpose() * R - Matrix3::Identity()).cwiseAbs().maxCoeff() > 1e-9 ||
      R.determinant() < 0.0)
    throw std::invalid_argument(name + " must be a rotation matrix (orthonormal, det +1)");
}

}  // namespace screwsim::check
