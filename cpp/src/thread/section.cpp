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

}  // namespace

void SortProfile(const double* rho, double* z, double* drho_dz, int n) {
  for (int i = 1; i < n; ++i) z[i] = std::max(z[i], z[i - 1]);
  for (int i = 0; i + 1 < n; ++i) {
    const double dz = z[i + 1] - z[i];
    drho_dz[i] = dz > 0.0 ? (rho[i + 1] - rho[i]) / dz : 0.0;
  }
}

SectionFrame MakeSectionFrame(const ThreadGeometry& screw, const Isometry3& X_hs, double cos_phi,
                              double sin_phi, const PhaseHint* hint) {
  return MakeSectionFrame(PoseTerms(screw, X_hs), cos_phi, sin_phi, hint);
}

namespace {

// ScrewProfile over the window [z_min, z_max] from the screw phase, the crest and root maps (a
// SectionFrame::VertexMap or a BlockMap) and ends(tip, &rho, &z), the end vertex at u_ax = 0
// (tip) or at the length.
template <class Map, class Ends>
[[gnu::always_inline]] inline int WindowedScrewProfile(const ProfileConsts& screw, double phase,
                                                       const Map& crest, const Map& root,
                                                       const Ends& ends, double z_min,
                                                       double z_max, double* rho, double* z,
                                                       double* drho_dz, double* slope,
                                                       bool* strict) {
  const double h = screw.half, L = screw.length;
  GridRange g;
  // Window in the screw's axial coordinate u: the preimage of [z_min, z_max] under both the
  // crest and the root map, padded by half a pitch.
  double u_lo = 0.0, u_hi = L;
  // (the delta^2 terms are far below the padding)
  const double z1c = MapZ1(crest), z1r = MapZ1(root);
  if (std::abs(z1c) > 0.05 && std::abs(z1r) > 0.05) {
    const double inv = 1.0 / (z1c * z1r);
    const double ic = z1r * inv, ir = z1c * inv;
    const double z0c = MapZ0(crest), z0r = MapZ0(root);
    const double c[4] = {(z_min - z0c) * ic, (z_max - z0c) * ic, (z_min - z0r) * ir,
                         (z_max - z0r) * ir};
    u_lo = std::max(0.0, std::min(std::min(c[0], c[1]), std::min(c[2], c[3])) - h);
    u_hi = std::min(L, std::max(std::max(c[0], c[1]), std::max(c[2], c[3])) + h);
    if (!(u_lo < u_hi)) return 0;
  }
  if (!MakeGridRange(phase, h, screw.inv_half, u_lo, u_hi, L, &g)) return 0;
  // the ends off the grid (u_start = 0, u_end = L)
  double start_rho = 0.0, start_z = 0.0, end_rho = 0.0, end_z = 0.0;
  if (!g.start_on_grid) ends(true, &start_rho, &start_z);
  if (!g.end_on_grid) ends(false, &end_rho, &end_z);
  return WriteScrewProfile(screw, phase, crest, root, g, start_rho, start_z, end_rho, end_z, rho,
                           z, drho_dz, slope, strict);
}

[[gnu::always_inline]] inline int ScrewProfileBody(const ProfileConsts& screw,
                                                   const SectionFrame& f, double z_min,
                                                   double z_max, double* rho, double* z,
                                                   double* drho_dz, double* slope,
                                                   bool* strict) {
  const double phase = f.screw_phase;
  auto ends = [&](bool tip, double* r, double* zz) __attribute__((always_inline)) {
    const double u = tip ? 0.0 : screw.length;
    ScrewVertex(f, screw.kappa, ProfileRadius(screw, u - phase), u, r, zz);
  };
  return WindowedScrewProfile(screw, phase, f.crest, f.root, ends, z_min, z_max, rho, z,
                              drho_dz, slope, strict);
}

[[gnu::always_inline]] inline int BlockProfileBody(const ProfileConsts& screw,
                                                   const FrameBlock& f, int l, double z_min,
                                                   double z_max, double* rho, double* z,
                                                   double* drho_dz, double* slope,
                                                   bool* strict) {
  auto ends = [&](bool tip, double* r, double* zz) __attribute__((always_inline)) {
    *r = tip ? f.tip_rho[l] : f.end_rho[l];
    *zz = tip ? f.tip_z[l] : f.end_z[l];
  };
  return WindowedScrewProfile(screw, f.screw_phase[l], BlockMap{&f.crest, l},
                              BlockMap{&f.root, l}, ends, z_min, z_max, rho, z, drho_dz, slope,
                              strict);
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

int ScrewProfile(const ProfileConsts& screw, const FrameBlock& f, int l, double z_min,
                 double z_max, double* rho, double* z, double* drho_dz, double* slope,
                 bool* strict) {
  return BlockProfileBody(screw, f, l, z_min, z_max, rho, z, drho_dz, slope, strict);
}

#if SCREWSIM_AVX2_KERNEL
SCREWSIM_TARGET_AVX2 int ScrewProfileAvx2(const ProfileConsts& screw, const SectionFrame& f,
                                      double z_min, double z_max, double* rho, double* z,
                                      double* drho_dz, double* slope, bool* strict) {
  return ScrewProfileBody(screw, f, z_min, z_max, rho, z, drho_dz, slope, strict);
}
SCREWSIM_TARGET_AVX2 int ScrewProfileAvx2(const ProfileConsts& screw, const FrameBlock& f, int l,
                                      double z_min, double z_max, double* rho, double* z,
                                      double* drho_dz, double* slope, bool* strict) {
  return BlockProfileBody(screw, f, l, z_min, z_max, rho, z, drho_dz, slope, strict);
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

}  // namespace screwsim::thread
