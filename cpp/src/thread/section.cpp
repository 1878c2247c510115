#include "screwsim/thread/section.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace screwsim::thread {

namespace {

// Profile radius of a thread at axial coordinate w measured from a crest.
inline double ProfileRadius(const ProfileConsts& g, double w) {
  const double q = w * g.inv_pitch;
  const double t = q - static_cast<double>(static_cast<long>(q) - (q < static_cast<long>(q)));
  // t in [0, 1): 0 crest, 1/2 root
  return g.major_radius - g.slope * g.pitch * std::min(t, 1.0 - t);
}

// Slope dr/du on grid interval m (from vertex m to m + 1): crests at even m.
inline double IntervalSlope(long m, double s) { return (m % 2 == 0) ? -s : s; }

// The largest m with m h <= x, and the smallest with m h >= x (inv_h = 1 / h; no libm call
// or division: |x / h| is far below 2^62 here, and the product's rounding is corrected).
inline long FloorDiv(double x, double h, double inv_h) {
  const double q = x * inv_h;
  long t = static_cast<long>(q);
  t -= (q < static_cast<double>(t));
  if (t * h > x) --t;
  else if ((t + 1) * h <= x) ++t;
  return t;
}
inline long CeilDiv(double x, double h, double inv_h) {
  const double q = x * inv_h;
  long t = static_cast<long>(q);
  t += (q > static_cast<double>(t));
  if (t * h < x) ++t;
  else if ((t - 1) * h >= x) --t;
  return t;
}

// The vertices of a triangle-wave grid u_m = phase + m h (m even: crest) covering [lo, hi],
// clipped to [0, top]: the first vertex is the grid vertex at or below lo, or the end 0; then
// the grid vertices m_first + 1 .. m_last strictly inside; the last is the grid vertex
// m_end (at or above hi) or the end `top`. m_first is the grid interval that starts at (or
// contains) the first vertex.
struct GridRange {
  long m_first = 0, m_last = 0, m_end = 0;
  bool start_on_grid = false, end_on_grid = false;
  double u_start = 0.0, u_end = 0.0;
  int count() const { return static_cast<int>(m_last - m_first) + 2; }
};

bool MakeGridRange(double phase, double h, double inv_h, double lo, double hi, double top,
                   GridRange* g) {
  const long m_lo = FloorDiv(lo - phase, h, inv_h), m_hi = CeilDiv(hi - phase, h, inv_h);
  long m = m_lo;
  bool start_on_grid = phase + m * h >= 0.0;
  if (!start_on_grid) {
    while (phase + (m + 1) * h <= 0.0) ++m;
    start_on_grid = phase + m * h >= 0.0;
  }
  g->u_start = start_on_grid ? phase + m * h : 0.0;
  g->end_on_grid = phase + m_hi * h <= top;
  g->u_end = g->end_on_grid ? phase + m_hi * h : top;
  if (!(g->u_start < g->u_end)) return false;
  long last = m_hi - 1;
  if (!g->end_on_grid) {
    while (last > m && !(phase + last * h < top)) --last;
  }
  g->m_first = m;
  g->m_last = last;
  g->m_end = m_hi;
  g->start_on_grid = start_on_grid;
  return true;
}

// Writes the segment slopes drho/dz (0 for zero-length segments), first making z
// non-decreasing where it is not (only past ~30 deg of tilt).
// Returns whether z is strictly increasing.
bool FinishProfile(const double* rho, double* z, double* drho_dz, int n) {
  bool sorted = true, strict = true;
  for (int i = 0; i + 1 < n; ++i) {
    const double dz = z[i + 1] - z[i];
    sorted &= dz >= 0.0;
    strict &= dz > 0.0;
    drho_dz[i] = dz > 0.0 ? (rho[i + 1] - rho[i]) / dz : 0.0;
  }
  if (!sorted) {
    for (int i = 1; i < n; ++i) z[i] = std::max(z[i], z[i - 1]);
    for (int i = 0; i + 1 < n; ++i) {
      const double dz = z[i + 1] - z[i];
      drho_dz[i] = dz > 0.0 ? (rho[i + 1] - rho[i]) / dz : 0.0;
    }
  }
  drho_dz[n - 1] = 0.0;
  return strict;
}

}  // namespace

SectionFrame MakeSectionFrame(const ThreadGeometry& screw, const Isometry3& X_hs, double cos_phi,
                              double sin_phi, const PhaseHint* hint) {
  return MakeSectionFrame(PoseTerms(screw, X_hs), cos_phi, sin_phi, hint);
}

namespace {

[[gnu::always_inline]] inline int ScrewProfileBody(const ProfileConsts& screw,
                                                   const SectionFrame& f, double z_min,
                                                   double z_max, double* rho, double* z,
                                                   double* drho_dz, double* slope,
                                                   bool* strict) {
  const double h = screw.half, L = screw.length, s = screw.slope;
  const double kappa = screw.kappa;
  const double phase = f.screw_phase;
  const SectionFrame::BaseExtras& x = f.extra;
  GridRange g;
  if (x.has != 0.0 && x.grid != 0.0 && z_min == x.z_min && z_max == x.z_max) {
    // worked out with the frame, for this window (FillSectionFrames)
    if (x.grid_empty != 0.0) return 0;
    g.m_first = static_cast<long>(x.m_first);
    g.m_last = static_cast<long>(x.m_last);
    g.m_end = static_cast<long>(x.m_end);
    g.start_on_grid = x.start_on_grid != 0.0;
    g.end_on_grid = x.end_on_grid != 0.0;
    g.u_start = x.u_start;
    g.u_end = x.u_end;
  } else {
    // Window in the screw's axial coordinate u: the preimage of [z_min, z_max] under both the
    // crest and the root map, padded by half a pitch.
    double u_lo = 0.0, u_hi = L;
    // (the delta^2 terms are far below the padding)
    if (std::abs(f.crest.z1) > 0.05 && std::abs(f.root.z1) > 0.05) {
      const double inv = 1.0 / (f.crest.z1 * f.root.z1);
      const double ic = f.root.z1 * inv, ir = f.crest.z1 * inv;
      const double c[4] = {(z_min - f.crest.z0) * ic, (z_max - f.crest.z0) * ic,
                           (z_min - f.root.z0) * ir, (z_max - f.root.z0) * ir};
      u_lo = std::max(0.0, std::min(std::min(c[0], c[1]), std::min(c[2], c[3])) - h);
      u_hi = std::min(L, std::max(std::max(c[0], c[1]), std::max(c[2], c[3])) + h);
      if (!(u_lo < u_hi)) return 0;
    }
    if (!MakeGridRange(phase, h, screw.inv_half, u_lo, u_hi, L, &g)) return 0;
  }
  const int n = g.count();
  // z ascending: in every sane pose the screw's axis points out of the hole (s_z ~ -h_z), so
  // z falls with u and the vertices are written from the back.
  const bool backwards = f.crest.z1 < 0.0;
  const int step = backwards ? -1 : 1;
  int k = backwards ? n - 1 : 0;          // vertex index of the next vertex in u order
  int sk = backwards ? n - 2 : 0;         // segment index of the next segment in u order
  auto grid_vertex = [&](long m, double u) {
    (m % 2 == 0 ? f.crest : f.root).Apply(u, &rho[k], &z[k]);
  };
  if (g.start_on_grid) {
    grid_vertex(g.m_first, g.u_start);
  } else if (x.has != 0.0) {  // (u_start = 0)
    rho[k] = x.tip_rho;
    z[k] = x.tip_z;
  } else {
    ScrewVertex(f, kappa, ProfileRadius(screw, g.u_start - phase), g.u_start,
                &rho[k], &z[k]);
  }
  slope[sk] = IntervalSlope(g.m_first, s);
  k += step;
  sk += step;
  for (long m = g.m_first + 1; m <= g.m_last; ++m) {
    grid_vertex(m, phase + m * h);
    slope[sk] = IntervalSlope(m, s);
    k += step;
    sk += step;
  }
  if (g.end_on_grid) {
    grid_vertex(g.m_end, g.u_end);
  } else if (x.has != 0.0) {  // (u_end = L)
    rho[k] = x.end_rho;
    z[k] = x.end_z;
  } else {
    ScrewVertex(f, kappa, ProfileRadius(screw, g.u_end - phase), g.u_end, &rho[k],
                &z[k]);
  }
  const bool is_strict = FinishProfile(rho, z, drho_dz, n);
  if (strict != nullptr) *strict = is_strict;
  return n;
}

}  // namespace

int ScrewProfile(const ProfileConsts& screw, const SectionFrame& f, double z_min, double z_max,
                 double* rho, double* z, double* drho_dz, double* slope, bool* strict) {
  return ScrewProfileBody(screw, f, z_min, z_max, rho, z, drho_dz, slope, strict);
}

int ScrewProfile(const ThreadGeometry& screw, const SectionFrame& f, double z_min, double z_max,
                 double* rho, double* z, double* drho_dz, double* slope, bool* strict) {
  return ScrewProfileBody(ProfileConsts(screw), f, z_min, z_max, rho, z, drho_dz, slope,
                          strict);
}

#if SCREWSIM_AVX2_KERNEL
SCREWSIM_TARGET_AVX2 int ScrewProfileAvx2(const ProfileConsts& screw, const SectionFrame& f,
                                      double z_min, double z_max, double* rho, double* z,
                                      double* drho_dz, double* slope, bool* strict) {
  return ScrewProfileBody(screw, f, z_min, z_max, rho, z, drho_dz, slope, strict);
}
#endif

int HoleProfile(const ThreadGeometry& hole, double lead_phase, double z_min, double z_max,
                double* rho, double* z, double* drho_dz, long* first_label) {
  const double s = hole.flank_slope();
  const double h = 0.5 * hole.pitch;
  const double a = std::max(0.0, z_min), b = std::min(hole.length, z_max);
  if (!(a < b)) return 0;
  GridRange g;
  const ProfileConsts c(hole);
  if (!MakeGridRange(lead_phase, h, c.inv_half, a, b, hole.length, &g)) return 0;
  const int n = g.count();
  if (first_label != nullptr) *first_label = g.m_first;
  // the hole's axis is h_z, so drho/dz is the flank slope of the grid interval
  rho[0] = g.start_on_grid ? (g.m_first % 2 == 0 ? hole.major_radius : hole.minor_radius)
                           : ProfileRadius(c, g.u_start - lead_phase);
  z[0] = g.u_start;
  drho_dz[0] = IntervalSlope(g.m_first, s);
  int k = 1;
  for (long m = g.m_first + 1; m <= g.m_last; ++m, ++k) {
    rho[k] = m % 2 == 0 ? hole.major_radius : hole.minor_radius;
    z[k] = lead_phase + m * h;
    drho_dz[k] = IntervalSlope(m, s);
  }
  rho[k] = g.end_on_grid ? (g.m_end % 2 == 0 ? hole.major_radius : hole.minor_radius)
                         : ProfileRadius(c, g.u_end - lead_phase);
  z[k] = g.u_end;
  drho_dz[k] = 0.0;
  return n;
}

int HoleWindow(const ProfileConsts& hole, double lead_phase, long full_first, int full_n,
               double z_min, double z_max, int* start, long* first_label) {
  const double h = hole.half;
  const double a = std::max(0.0, z_min), b = std::min(hole.length, z_max);
  if (!(a < b) || full_n < 2) return 0;
  const double inv_h = hole.inv_half;
  // the window's first vertex: grid vertex m_lo when it lies in the hole (vertex m_lo - first
  // of the full profile), else the end z = 0 (vertex 0); its last: grid vertex m_hi, or the
  // end z = depth (the full profile's last vertex). As MakeGridRange: the same arithmetic.
  const long m_lo = FloorDiv(a - lead_phase, h, inv_h), m_hi = CeilDiv(b - lead_phase, h, inv_h);
  const int s = lead_phase + m_lo * h >= 0.0 ? static_cast<int>(m_lo - full_first) : 0;
  const int e = lead_phase + m_hi * h <= hole.length ? static_cast<int>(m_hi - full_first)
                                                     : full_n - 1;
  if (e <= s) return 0;
  *start = s;
  *first_label = full_first + s;
  return e - s + 1;
}

}  // namespace screwsim::thread
