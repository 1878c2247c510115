#include "screwsim/thread/section.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace screwsim::thread {

namespace {

// Profile radius of a thread at axial coordinate w measured from a crest.
inline double ProfileRadius(const ThreadGeometry& g, double w) {
  const double t = w / g.pitch - std::floor(w / g.pitch);  // in [0, 1): 0 crest, 1/2 root
  return g.major_radius - g.flank_slope() * g.pitch * std::min(t, 1.0 - t);
}

// Slope dr/du on grid interval m (from vertex m to m + 1): crests at even m.
inline double IntervalSlope(long m, double s) { return (m % 2 == 0) ? -s : s; }

inline long FloorDiv(double x, double h) { return static_cast<long>(std::floor(x / h)); }
inline long CeilDiv(double x, double h) { return static_cast<long>(std::ceil(x / h)); }

void AffineMap(const SectionFrame& f, double kappa, double r, double* rho0, double* rho1,
               double* z0, double* z1) {
  const double den = r * f.a_up + kappa * f.a_z;
  double d0 = 0.0, d1 = 0.0;
  if (std::abs(den) > 0.1 * r) {
    d0 = -f.m_t / den;
    d1 = -f.a_z / den;
  }
  const double tb = r * f.b_up + kappa * f.b_z, tc = r * f.c_up + kappa * f.c_z;
  *rho0 = f.e_t + r * f.b_u + d0 * tb;
  *rho1 = f.b_z + d1 * tb;
  *z0 = f.t_z + r * f.c_u + d0 * tc;
  *z1 = f.c_z + d1 * tc;
}

// Vertices of a triangle-wave grid u_m = phase + m h (m even: crest) covering [lo, hi]
// clipped to [0, top]: the first vertex is the grid vertex at or below lo, or the end 0; the
// last the grid vertex at or above hi, or the end `top`. Calls emit(u, m, on_grid) in order,
// m being the grid interval that starts at (or contains) u.
template <class Emit>
int GridVertices(double phase, double h, double lo, double hi, double top, Emit&& emit) {
  const long m_lo = FloorDiv(lo - phase, h), m_hi = CeilDiv(hi - phase, h);
  long m = m_lo;
  bool start_on_grid = phase + m * h >= 0.0;
  if (!start_on_grid) {
    while (phase + (m + 1) * h <= 0.0) ++m;
    start_on_grid = phase + m * h >= 0.0;
  }
  const double u_start = start_on_grid ? phase + m * h : 0.0;
  const bool end_on_grid = phase + m_hi * h <= top;
  const double u_end = end_on_grid ? phase + m_hi * h : top;
  if (!(u_start < u_end)) return 0;
  int n = 0;
  emit(u_start, m, start_on_grid);
  ++n;
  for (++m;; ++m) {
    const double u = phase + m * h;
    if (end_on_grid ? m >= m_hi : !(u < u_end)) break;
    emit(u, m, true);
    ++n;
  }
  emit(u_end, end_on_grid ? m_hi : m - 1, end_on_grid);
  return n + 1;
}

}  // namespace

SectionFrame MakeSectionFrame(const ThreadGeometry& screw, const Isometry3& X_hs, double cos_phi,
                              double sin_phi) {
  SectionFrame f;
  const Matrix3& R = X_hs.linear();
  const Vector3& t = X_hs.translation();
  const double kappa = screw.lead_per_radian();
  f.cos_phi = cos_phi;
  f.sin_phi = sin_phi;
  f.b = cos_phi * R.row(0).transpose() + sin_phi * R.row(1).transpose();  // R^T e_rho
  const Vector3 a = -sin_phi * R.row(0).transpose() + cos_phi * R.row(1).transpose();  // R^T m
  f.c = R.row(2).transpose();                                              // R^T h_z
  f.o = -(R.transpose() * t);
  // Radial direction u of the screw's half-plane parallel to P_phi: u . a = 0, u . b > 0.
  double ux = a.y(), uy = -a.x();
  double nrm = std::hypot(ux, uy);
  if (nrm < 1e-12) {  // screw axis normal to P_phi (a 90 deg tilt): any u will do
    ux = f.b.x();
    uy = f.b.y();
    nrm = std::hypot(ux, uy);
    if (nrm < 1e-12) {
      ux = 1.0;
      uy = 0.0;
      nrm = 1.0;
    }
  }
  ux /= nrm;
  uy /= nrm;
  if (f.b.x() * ux + f.b.y() * uy < 0.0) {
    ux = -ux;
    uy = -uy;
  }
  const double upx = -uy, upy = ux;  // u_perp = s_z x u
  double phase = std::fmod(kappa * std::atan2(uy, ux), screw.pitch);
  if (phase < 0.0) phase += screw.pitch;
  f.screw_phase = phase;
  f.m_t = -sin_phi * t.x() + cos_phi * t.y();
  f.e_t = cos_phi * t.x() + sin_phi * t.y();
  f.t_z = t.z();
  f.a_z = a.z();
  f.a_up = a.x() * upx + a.y() * upy;
  f.b_u = f.b.x() * ux + f.b.y() * uy;
  f.b_z = f.b.z();
  f.b_up = f.b.x() * upx + f.b.y() * upy;
  f.c_u = f.c.x() * ux + f.c.y() * uy;
  f.c_z = f.c.z();
  f.c_up = f.c.x() * upx + f.c.y() * upy;
  AffineMap(f, kappa, screw.major_radius, &f.crest_rho0, &f.crest_rho1, &f.crest_z0,
            &f.crest_z1);
  AffineMap(f, kappa, screw.minor_radius, &f.root_rho0, &f.root_rho1, &f.root_z0, &f.root_z1);
  return f;
}

int ScrewProfile(const ThreadGeometry& screw, const SectionFrame& f, double z_min, double z_max,
                 double* rho, double* z, double* slope) {
  const double h = 0.5 * screw.pitch, L = screw.length, s = screw.flank_slope();
  const double kappa = screw.lead_per_radian();
  // Window in the screw's axial coordinate u: the preimage of [z_min, z_max] under both the
  // crest and the root map, padded by half a pitch.
  double u_lo = 0.0, u_hi = L;
  if (std::abs(f.crest_z1) > 0.05 && std::abs(f.root_z1) > 0.05) {
    const double c[4] = {(z_min - f.crest_z0) / f.crest_z1, (z_max - f.crest_z0) / f.crest_z1,
                         (z_min - f.root_z0) / f.root_z1, (z_max - f.root_z0) / f.root_z1};
    u_lo = std::max(0.0, std::min(std::min(c[0], c[1]), std::min(c[2], c[3])) - h);
    u_hi = std::min(L, std::max(std::max(c[0], c[1]), std::max(c[2], c[3])) + h);
    if (!(u_lo < u_hi)) return 0;
  }
  int k = 0;
  const int n = GridVertices(f.screw_phase, h, u_lo, u_hi, L, [&](double u, long m, bool grid) {
    if (grid && m % 2 == 0) {
      rho[k] = f.crest_rho0 + f.crest_rho1 * u;
      z[k] = f.crest_z0 + f.crest_z1 * u;
    } else if (grid) {
      rho[k] = f.root_rho0 + f.root_rho1 * u;
      z[k] = f.root_z0 + f.root_z1 * u;
    } else {
      ScrewVertex(f, kappa, ProfileRadius(screw, u - f.screw_phase), u, &rho[k], &z[k]);
    }
    slope[k] = IntervalSlope(m, s);
    ++k;
  });
  if (n < 2) return 0;
  // z ascending: the screw's axis points out of the hole (s_z ~ -h_z) in every sane pose.
  if (z[n - 1] < z[0]) {
    std::reverse(rho, rho + n);
    std::reverse(z, z + n);
    std::reverse(slope, slope + n - 1);
  }
  for (int i = 1; i < n; ++i) z[i] = std::max(z[i], z[i - 1]);
  return n;
}

int HoleProfile(const ThreadGeometry& hole, double lead_phase, double z_min, double z_max,
                double* rho, double* z) {
  const double h = 0.5 * hole.pitch;
  const double a = std::max(0.0, z_min), b = std::min(hole.length, z_max);
  if (!(a < b)) return 0;
  int k = 0;
  const int n = GridVertices(lead_phase, h, a, b, hole.length, [&](double u, long m, bool grid) {
    rho[k] = !grid ? ProfileRadius(hole, u - lead_phase)
                   : (m % 2 == 0 ? hole.major_radius : hole.minor_radius);
    z[k] = u;
    ++k;
  });
  return n < 2 ? 0 : n;
}

}  // namespace screwsim::thread
