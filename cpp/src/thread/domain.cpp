// The thread model's domain (model.hpp, CheckThreadPose; docs/THREAD_MODEL.md, "Domain") and
// the entry points that apply it before the kernels of model.cpp.
#include <algorithm>
#include <cmath>
#include <limits>

#include "screwsim/thread/model.hpp"

namespace screwsim::thread {

namespace {

// tan(kMaxTilt) = 1 / sqrt(3): the tilt test without an atan2
constexpr double kTanMaxTilt = 0.57735026918962576451;

// The part [u0, u1] of the screw axis (u from the tip along s_z, in [0, length]) whose points
// z(u) = pz + u az lie in (z_lo, z_hi); false if there is none.
bool AxisBand(double pz, double az, double length, double z_lo, double z_hi, double* u0,
              double* u1) {
  double lo, hi;
  if (az < 0.0) {
    lo = (pz - z_hi) / -az;
    hi = (pz - z_lo) / -az;
  } else if (az > 0.0) {
    lo = (z_lo - pz) / az;
    hi = (z_hi - pz) / az;
  } else {
    if (!(pz > z_lo && pz < z_hi)) return false;
    lo = 0.0;
    hi = length;
  }
  *u0 = std::max(0.0, lo);
  *u1 = std::min(length, hi);
  return *u0 < *u1;
}

// v scaled down to norm `bound` where it is longer (zero where it is not finite).
Vector3 Bounded(const Vector3& v, double bound) {
  const double big = v.cwiseAbs().maxCoeff();
  if (!std::isfinite(big)) return Vector3::Zero();
  const double n = big * (v / big).norm();
  return n > bound ? Vector3(v * (bound / n)) : v;
}

}  // namespace

PoseDomainCheck CheckThreadPose(const ThreadModel& model, const Isometry3& X_hs, bool full) {
  PoseDomainCheck out;
  const Matrix3& R = X_hs.linear();
  const Vector3& p = X_hs.translation();
  if (!(R.allFinite() && p.allFinite())) return out;  // out of the hole: no force
  const ThreadGeometry& screw = model.screw();
  const double depth = model.hole().length;
  const double ax = R(0, 2), ay = R(1, 2), az = R(2, 2);  // s_z in {h}
  const double sin_tilt = std::sqrt(ax * ax + ay * ay);
  // (the screw's cross-section reaches c1 sin(theta) above and below its axis point)
  const double reach = screw.major_radius * sin_tilt;
  if (full) out.tilt = std::atan2(sin_tilt, -az);
  out.tilted = !(sin_tilt <= kTanMaxTilt * -az);  // theta > kMaxTilt (-az > 0 within it)
  double u0, u1;
  if ((!out.tilted || full) && AxisBand(p.z(), az, screw.length, -reach - screw.pitch,
                                        depth + reach + screw.pitch, &u0, &u1)) {
    auto rho = [&](double u) {
      const double x = p.x() + u * ax, y = p.y() + u * ay;
      return std::sqrt(x * x + y * y);  // (an overflow to inf decides as well)
    };
    // (the distance from the hole axis is convex along the screw axis: largest at an end)
    out.radial_offset = std::max(rho(u0), rho(u1));
    if (!out.tilted && out.radial_offset <= model.max_radial_offset()) {
      out.domain = PoseDomain::kInDomain;
      return out;
    }
    if (full) {  // the distance for a message, without the overflow
      out.radial_offset = std::max(std::hypot(p.x() + u0 * ax, p.y() + u0 * ay),
                                   std::hypot(p.x() + u1 * ax, p.y() + u1 * ay));
    }
  }
  // the screw's solid spans z in [bottom, top]
  const double z_end = p.z() + screw.length * az;
  const double top = std::max(p.z(), z_end) + reach, bottom = std::min(p.z(), z_end) - reach;
  out.domain = top > 0.0 && bottom < depth ? PoseDomain::kOutside : PoseDomain::kOutOfHole;
  return out;
}

void CalcThreadWrench(const ThreadModel& model, const Isometry3& X_hs, const Vector6& V_hs,
                      ThreadData* data, ThreadWrench* out) {
  if (CheckThreadPose(model, X_hs, false).domain != PoseDomain::kInDomain) {
    *out = ThreadWrench{};
    return;
  }
  if (V_hs.head<3>().squaredNorm() <= kMaxLinearSpeed * kMaxLinearSpeed &&
      V_hs.tail<3>().squaredNorm() <= kMaxAngularSpeed * kMaxAngularSpeed) {
    internal::CalcThreadWrenchInDomain(model, X_hs, V_hs, data, out);
    return;
  }
  Vector6 V;
  V << Bounded(V_hs.head<3>(), kMaxLinearSpeed), Bounded(V_hs.tail<3>(), kMaxAngularSpeed);
  internal::CalcThreadWrenchInDomain(model, X_hs, V, data, out);
}

void CalcThreadSection(const ThreadModel& model, double phi, const Isometry3& X_hs,
                       ThreadSection* out) {
  if (CheckThreadPose(model, X_hs, false).domain == PoseDomain::kInDomain) {
    internal::CalcThreadSectionInDomain(model, phi, X_hs, out);
    return;
  }
  // the hole's profile only, as CalcThreadSectionInDomain writes it
  const ThreadGeometry& hole = model.hole();
  *out = ThreadSection{};
  out->phi = phi;
  double phi_w = std::fmod(phi, kTwoPi);
  if (phi_w < 0.0) phi_w += kTwoPi;
  double lead_phase = hole.lead_per_radian() * phi_w;
  if (lead_phase >= hole.pitch) lead_phase -= hole.pitch;
  const int nh_max = MaxProfileVertices(hole);
  std::vector<double> hr(nh_max), hz(nh_max), hk(nh_max);
  const double inf = std::numeric_limits<double>::infinity();
  const int nh = HoleProfile(hole, lead_phase, -inf, inf, hr.data(), hz.data(), hk.data());
  out->hole_rho.assign(hr.begin(), hr.begin() + nh);
  out->hole_z.assign(hz.begin(), hz.begin() + nh);
  out->region_start.push_back(0);
}

}  // namespace screwsim::thread
