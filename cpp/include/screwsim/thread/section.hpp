// Axial cross-sections of the screw and the hole, and the plane sweep over them (paper III-A).
//
// The section at angle phi is the half-plane P_phi of {h}: points rho e_rho + z h_z with
// e_rho = (cos phi, sin phi, 0), rho >= 0. A profile is a polyline of (rho, z) vertices with
// z non-decreasing; material lies at rho < r_screw(z) for the screw and at rho > r_hole(z) for
// the hole wall. The penetration region is
//
//   Omega(phi) = { (rho, z) : r_hole(z) < rho < r_screw(z),  z in both profiles' z-ranges }.
//
// Hole profile: exact. The hole's thread is a helicoid about h_z, so P_phi cuts it in the
// triangle wave r_hole(z) = f_hole(z - kappa phi), clipped to z in [0, depth].
//
// Screw profile (tilted or offset screw): the paper cuts the screw in its own half-plane and
// ignores the mismatch with P_phi. We do better, at almost no extra cost:
//  1. take the screw's half-plane whose radial direction u (in {s}) is parallel to P_phi
//     (R u . m = 0, m = e_z x e_rho the normal of P_phi; the sign with R u . e_rho > 0);
//  2. every profile vertex (r, u_ax) of that half-plane lies on a helix of the thread (crest,
//     root, or an end point); turn it along that helix by the angle delta that brings it onto
//     the plane of P_phi, to first order:
//        m.(t + R (r u + u_ax e_z)) + delta m.R (r u_perp + kappa e_z) = 0,
//     and place it on the helix to second order in delta:
//        q = t + R (r (1 - delta^2 / 2) u + r delta u_perp + (u_ax + kappa delta) e_z);
//  3. project onto P_phi: rho = e_rho . q, z = e_z . q.
// delta ~ (lateral offset + tilt x axial distance) / r. The vertices lie on the true helices
// and on P_phi up to O(r delta^3) (0.4 um at delta = 0.075, i.e. a 0.3 mm offset at r = 4 mm),
// where the paper's plain projection is off by kappa delta axially (12 um there). Flanks are
// straight chords between the vertices. For a fixed r, delta is affine in u_ax and the map
// u_ax -> (rho, z) is quadratic, so crest and root vertices cost a few multiply-adds each.
//
// The sweep walks the merged vertex lists once (linear time): between two consecutive
// breakpoints both profiles are straight, so d(z) = r_screw - r_hole is linear and changes
// sign at most once; each strip where d > 0 is a trapezoid (or triangle) whose area and first
// moments are exact closed forms.
#pragma once

#include <algorithm>
#include <cmath>

#include "screwsim/notation.hpp"
#include "screwsim/thread/geometry.hpp"

// The wrench's kernel is compiled twice where the compiler can (GCC >= 11 on x86-64): for the
// baseline x86-64 (SSE2) and for CPUs with AVX2 and FMA (Intel Haswell, AMD Zen and later),
// and model.cpp picks one at run time (ThreadKernel() in model.hpp).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 11 && \
    !defined(SCREWSIM_NO_AVX2_KERNEL)
#define SCREWSIM_AVX2_KERNEL 1
#define SCREWSIM_TARGET_AVX2 __attribute__((target("avx2,fma")))
#else
#define SCREWSIM_AVX2_KERNEL 0
#define SCREWSIM_TARGET_AVX2
#endif

namespace screwsim::thread {

// Everything about one section that does not depend on the vertex: the plane, the screw's
// matching half-plane, and the affine maps of its crest and root vertices.
struct SectionFrame {
  // Crest phase of the screw's matching half-plane: crests at u_ax = screw_phase + n p.
  double screw_phase = 0.0;
  // The half-plane's radial direction u = (cos psi, sin psi, 0) in {s}, psi in [-pi, pi].
  double psi = 0.0, u_x = 1.0, u_y = 0.0;
  // For the screw vertex (r, u_ax):  delta = -(m_t + u_ax a_z) / (r a_up + kappa a_z),
  //   rho = e_t + r (1 - delta^2/2) b_u + r delta b_up + (u_ax + kappa delta) b_z,
  //   z   = t_z + r (1 - delta^2/2) c_u + r delta c_up + (u_ax + kappa delta) c_z.
  double m_t = 0, a_z = 0, a_up = 0, e_t = 0, b_u = 0, b_z = 0, b_up = 0, t_z = 0, c_u = 0,
         c_z = 0, c_up = 0;
  // The same for r = c1 (crest) and r = c2 (root):  delta = d0 + d1 u_ax,
  //   rho = rho0 + rho1 u_ax + rho2 delta^2,  z = z0 + z1 u_ax + z2 delta^2.
  struct VertexMap {
    double d0 = 0, d1 = 0, rho0 = 0, rho1 = 0, rho2 = 0, z0 = 0, z1 = 0, z2 = 0;
    void Apply(double u, double* rho, double* z) const {
      const double d = d0 + d1 * u, d2 = d * d;
      *rho = rho0 + rho1 * u + rho2 * d2;
      *z = z0 + z1 * u + z2 * d2;
    }
  };
  VertexMap crest, root;
  // {s}-coordinates of a point of P_phi:  q_s = rho b + z c - R^T t  (b = R^T e_rho,
  // c = R^T h_z).
  Vector3 b = Vector3::UnitX(), c = Vector3::UnitZ();
};

// A guess of the angle psi of the section's radial direction u in {s}, e.g. the previous
// section's turned by the spacing: the frame then finds psi as the guess plus a small
// correction (a short series instead of atan2), or by atan2 when the guess is off.
struct PhaseHint {
  double angle = 0.0, cos = 1.0, sin = 0.0;
};

// What the frames of all sections of one screw pose share.
struct PoseTerms {
  double R[3][3];  // R_hs
  double tx, ty, tz;  // p_HoSo
  double kappa, pitch, major_radius, minor_radius;
  PoseTerms(const ThreadGeometry& screw, const Isometry3& X_hs)
      : tx(X_hs.translation().x()), ty(X_hs.translation().y()), tz(X_hs.translation().z()),
        kappa(screw.lead_per_radian()), pitch(screw.pitch), major_radius(screw.major_radius),
        minor_radius(screw.minor_radius) {
    for (int i = 0; i < 3; ++i) {
      for (int k = 0; k < 3; ++k) R[i][k] = X_hs.linear()(i, k);
    }
  }
};

// The pieces of a frame that FillSectionFrame and FillSectionFrames (its lanes) both compute,
// written once for T = double (one section) and T = a vector of lanes (several): the same
// operations in the same order either way, so the same bits.
template <class T>
struct VertexTerms {  // SectionFrame's m_t ... c_up
  T m_t, a_z, a_up, e_t, b_u, b_z, b_up, t_z, c_u, c_z, c_up;
};

// asin(x) / x for the small cross product x of psi's hint, from x^2 (|x| < 0.02 leaves terms
// below 1e-27; below |x| = 1e-4, a screw within ~0.01 rad of the hole's axis, the x^7 term is
// below 1e-29)
// (results through pointers: GCC warns of ABI changes where a function returns an AVX vector)
template <class T>
[[gnu::always_inline]] inline void AsinOverX(const T& x2, T* out) {
  *out = x2 < 1e-8 ? 1.0 + x2 * (1.0 / 6 + x2 * (3.0 / 40))
                   : 1.0 + x2 * (1.0 / 6 + x2 * (3.0 / 40 + x2 * (5.0 / 112 + x2 * (35.0 / 1152 +
                     x2 * (63.0 / 2816 + x2 * (231.0 / 13312))))));
}

// psi back into [-pi, pi] after the hint's step, and the crest phase kappa psi in [0, p)
inline double WrapPsi(double psi) {
  if (psi > kPi) psi -= kTwoPi;
  if (psi < -kPi) psi += kTwoPi;
  return psi;
}
inline double ScrewPhase(double kappa, double pitch, double psi) {
  double phase = kappa * psi;  // in [-p/2, p/2]
  if (phase < 0.0) phase += pitch;
  if (phase >= pitch) phase -= pitch;
  return phase;
}

// The map of the screw's section vertices of radius r (see SectionFrame).
template <class T>
struct VertexMapTerms {  // SectionFrame::VertexMap's d0 ... z2
  T d0, d1, rho0, rho1, rho2, z0, z1, z2;
};
template <class T>
[[gnu::always_inline]] inline void VertexMapOf(const VertexTerms<T>& f, double kappa, double r,
                                               VertexMapTerms<T>* out) {
  VertexMapTerms<T>& v = *out;
  const T den = r * f.a_up + kappa * f.a_z;
  // |den| > 0.1 r, else the screw axis lies in P_phi's normal direction: delta 0
  const auto ok = (den < 0.0 ? -den : den) > 0.1 * r;
  const T inv = -1.0 / den;
  v.d0 = ok ? f.m_t * inv : T{};
  v.d1 = ok ? f.a_z * inv : T{};
  // rho = e_t + r b_u + u b_z + delta (r b_up + kappa b_z) - (r b_u / 2) delta^2, same for z
  const T tb = r * f.b_up + kappa * f.b_z, tc = r * f.c_up + kappa * f.c_z;
  v.rho0 = f.e_t + r * f.b_u + v.d0 * tb;
  v.rho1 = f.b_z + v.d1 * tb;
  v.rho2 = -0.5 * r * f.b_u;
  v.z0 = f.t_z + r * f.c_u + v.d0 * tc;
  v.z1 = f.c_z + v.d1 * tc;
  v.z2 = -0.5 * r * f.c_u;
}

inline VertexTerms<double> TermsOf(const SectionFrame& f) {
  return {f.m_t, f.a_z, f.a_up, f.e_t, f.b_u, f.b_z, f.b_up, f.t_z, f.c_u, f.c_z, f.c_up};
}

inline SectionFrame::VertexMap MakeVertexMap(const SectionFrame& f, double kappa, double r) {
  VertexMapTerms<double> v;
  VertexMapOf(TermsOf(f), kappa, r, &v);
  return {v.d0, v.d1, v.rho0, v.rho1, v.rho2, v.z0, v.z1, v.z2};
}

// The screw's section vertex for a point (r, u_ax) of its matching half-plane (the formulas
// of SectionFrame for one point).
template <class T>
[[gnu::always_inline]] inline void ScrewVertexOf(const VertexTerms<T>& f, double kappa,
                                                 const T& r, const T& u_ax, T* rho, T* z) {
  const T den = r * f.a_up + kappa * f.a_z;
  const T delta = (den < 0.0 ? -den : den) > 0.1 * r ? -(f.m_t + u_ax * f.a_z) / den : T{};
  const T rr = r * (1.0 - 0.5 * delta * delta), rd = r * delta, ua = u_ax + kappa * delta;
  *rho = f.e_t + rr * f.b_u + rd * f.b_up + ua * f.b_z;
  *z = f.t_z + rr * f.c_u + rd * f.c_up + ua * f.c_z;
}

// Frame of the section at (cos_phi, sin_phi) for the screw pose X_hs (pose of {s} in {h}),
// written over *out (every member). With a hint (see PhaseHint) the angle psi costs a short
// series instead of an atan2.
[[gnu::always_inline]] inline void FillSectionFrame(const PoseTerms& p, double cos_phi,
                                                    double sin_phi, const PhaseHint* hint,
                                                    SectionFrame* out) {
  SectionFrame& f = *out;
  // b = R^T e_rho, a = R^T m, c = R^T h_z (rows of R)
  const double bx = cos_phi * p.R[0][0] + sin_phi * p.R[1][0];
  const double by = cos_phi * p.R[0][1] + sin_phi * p.R[1][1];
  const double bz = cos_phi * p.R[0][2] + sin_phi * p.R[1][2];
  const double ax = -sin_phi * p.R[0][0] + cos_phi * p.R[1][0];
  const double ay = -sin_phi * p.R[0][1] + cos_phi * p.R[1][1];
  const double az = -sin_phi * p.R[0][2] + cos_phi * p.R[1][2];
  const double cx = p.R[2][0], cy = p.R[2][1], cz = p.R[2][2];
  f.b = Vector3(bx, by, bz);
  f.c = Vector3(cx, cy, cz);
  // Radial direction u of the screw's half-plane parallel to P_phi: u . a = 0, u . b > 0.
  double ux = ay, uy = -ax;
  double nrm = std::sqrt(ux * ux + uy * uy);
  if (nrm < 1e-12) {  // screw axis normal to P_phi (a 90 deg tilt): any u will do
    ux = bx;
    uy = by;
    nrm = std::sqrt(ux * ux + uy * uy);
    if (nrm < 1e-12) {
      ux = 1.0;
      uy = 0.0;
      nrm = 1.0;
    }
  }
  const double inv_nrm = 1.0 / nrm;
  ux *= inv_nrm;
  uy *= inv_nrm;
  if (bx * ux + by * uy < 0.0) {
    ux = -ux;
    uy = -uy;
  }
  const double upx = -uy, upy = ux;  // u_perp = s_z x u
  // psi = atan2(uy, ux); near a guess, as the guess plus asin of the small cross product
  double psi;
  const double cr = hint ? hint->cos * uy - hint->sin * ux : 1.0;
  const double dt = hint ? hint->cos * ux + hint->sin * uy : -1.0;
  if (hint && dt > 0.0 && std::abs(cr) < 0.02) {
    double series;
    AsinOverX(cr * cr, &series);
    psi = WrapPsi(hint->angle + cr * series);
  } else {
    psi = std::atan2(uy, ux);
  }
  f.psi = psi;
  f.u_x = ux;
  f.u_y = uy;
  f.screw_phase = ScrewPhase(p.kappa, p.pitch, psi);
  f.m_t = -sin_phi * p.tx + cos_phi * p.ty;
  f.e_t = cos_phi * p.tx + sin_phi * p.ty;
  f.t_z = p.tz;
  f.a_z = az;
  f.a_up = ax * upx + ay * upy;
  f.b_u = bx * ux + by * uy;
  f.b_z = bz;
  f.b_up = bx * upx + by * upy;
  f.c_u = cx * ux + cy * uy;
  f.c_z = cz;
  f.c_up = cx * upx + cy * upy;
  f.crest = MakeVertexMap(f, p.kappa, p.major_radius);
  f.root = MakeVertexMap(f, p.kappa, p.minor_radius);
}

// The same, returned.
[[gnu::always_inline]] inline SectionFrame MakeSectionFrame(const PoseTerms& p, double cos_phi,
                                                            double sin_phi,
                                                            const PhaseHint* hint = nullptr) {
  SectionFrame f;
  FillSectionFrame(p, cos_phi, sin_phi, hint, &f);
  return f;
}

// The same, from the geometry and pose.
SectionFrame MakeSectionFrame(const ThreadGeometry& screw, const Isometry3& X_hs, double cos_phi,
                              double sin_phi, const PhaseHint* hint = nullptr);

// A thread's numbers that the profile functions use in every section, worked out once (the
// same expressions as ThreadGeometry's, so the same bits).
struct ProfileConsts {
  double pitch, half, inv_pitch, inv_half, length, slope, kappa, major_radius, minor_radius;
  explicit ProfileConsts(const ThreadGeometry& g)
      : pitch(g.pitch), half(0.5 * g.pitch), inv_pitch(1.0 / g.pitch),
        inv_half(2.0 * inv_pitch), length(g.length), slope(g.flank_slope()),
        kappa(g.lead_per_radian()), major_radius(g.major_radius),
        minor_radius(g.minor_radius) {}
};

// Sections per FrameBlock (below): the most lanes FillSectionFrames works on at once.
constexpr int kFrameLanes = 4;

template <int W>
struct FrameLanes {
  typedef double type __attribute__((vector_size(8 * W)));
};

// The square roots of W lanes, two at a time with SSE2's sqrtpd (IEEE, as sqrt is on each
// lane alone; per lane, std::sqrt would also check each root for errno), or lane by lane off
// x86-64.
template <int W>
[[gnu::always_inline]] inline void LaneSqrt(const typename FrameLanes<W>::type& x,
                                            typename FrameLanes<W>::type* out) {
#if defined(__x86_64__) && defined(__GNUC__)
  typedef double V2 __attribute__((vector_size(16)));
  for (int l = 0; l < W; l += 2) {
    const V2 r = __builtin_ia32_sqrtpd(V2{x[l], x[l + 1]});
    (*out)[l] = r[0];
    (*out)[l + 1] = r[1];
  }
#else
  for (int l = 0; l < W; ++l) (*out)[l] = __builtin_sqrt(x[l]);
#endif
}

// The truncation to a whole number that ScrewProfile's floors and ceilings start from
// (static_cast<long>), on all lanes at once: through 32-bit integers (cvttpd2dq and back, one
// instruction each way instead of two per lane), which hold every value whose truncation is
// used: |q| <= 2 length / pitch + 2 with length / pitch <= kMaxTurns (a window outside
// [0, length] is empty, and its floors go unread).
template <int W>
[[gnu::always_inline]] inline void LaneTrunc(const typename FrameLanes<W>::type& q,
                                             typename FrameLanes<W>::type* t) {
  typedef int I __attribute__((vector_size(4 * W)));
  static_assert(2.0 * kMaxTurns + 2.0 < 2147483647.0, "LaneTrunc's range");
  *t = __builtin_convertvector(__builtin_convertvector(q, I), typename FrameLanes<W>::type);
}

// The base sections' frames, kFrameLanes sections to a block, field by field (lane l of every
// array is section 4 b + l of block b): all that a base section's screw profile and elements
// read, which FillSectionFrames writes with one vector store per field of W lanes (stored
// frame by frame as SectionFrames, the scattered lanes cost ~0.1 us of a 2-thread wrench on
// an AMD EPYC). The rest of a SectionFrame (u, psi and the terms of a screw vertex) is left
// out: a base section reads it nowhere, not even where its grid range is left to ScrewProfile
// (grid 0), for its end vertices are here.
struct FrameBlock {
  static constexpr int L = kFrameLanes;
  // section j >= 0 is lane Lane(j) of block Block(j)
  static int Block(int j) { return static_cast<int>(static_cast<unsigned>(j) / L); }
  static int Lane(int j) { return static_cast<int>(static_cast<unsigned>(j) % L); }
  // a crest or root VertexMap
  struct Map {
    double d0[L], d1[L], rho0[L], rho1[L], rho2[L], z0[L], z1[L], z2[L];
  };
  double screw_phase[L];
  Map crest, root;
  // ScrewProfile's end vertices (u_ax = 0 and u_ax = length, at the profile's radius there)
  // and, where grid is 1, its grid range for the axial window [z_min, z_max] that
  // FillSectionFrames was given (grid_empty: nothing reaches it); flags 1 or 0
  double tip_rho[L], tip_z[L], end_rho[L], end_z[L], grid[L], grid_empty[L], m_first[L],
      m_last[L], m_end[L], start_on_grid[L], end_on_grid[L], u_start[L], u_end[L];
  double b_x[L], b_y[L], b_z[L];  // b = R^T e_rho (c = R^T h_z is every section's)
};

// The crest or root map of lane l of a FrameBlock, applied as SectionFrame::VertexMap::Apply.
struct BlockMap {
  const FrameBlock::Map* m;
  int l;
  void Apply(double u, double* rho, double* z) const {
    const SectionFrame::VertexMap v{m->d0[l],   m->d1[l], m->rho0[l], m->rho1[l],
                                    m->rho2[l], m->z0[l], m->z1[l],   m->z2[l]};
    v.Apply(u, rho, z);
  }
};
// A group's W lanes v into lanes [l0, l0 + W) of a FrameBlock field: one vector store.
template <class V>
[[gnu::always_inline]] inline void PutLanes(double* field, int l0, const V& v) {
  __builtin_memcpy(field + l0, &v, sizeof(V));
}

inline double MapZ0(const SectionFrame::VertexMap& m) { return m.z0; }
inline double MapZ0(const BlockMap& m) { return m.m->z0[m.l]; }
inline double MapZ1(const SectionFrame::VertexMap& m) { return m.z1; }
inline double MapZ1(const BlockMap& m) { return m.m->z1[m.l]; }

// The base frames of the sections j = 0 .. n-1 at (cos_phi[j], sin_phi[j]), each section's
// phase hint taken from the one before it (the spacing's cosine and sine: cos_d, sin_d; dphi),
// written over the blocks out[0 .. (n - 1) / kFrameLanes] with the end vertices and grid
// ranges for the axial window [z_min, z_max]: what FillSectionFrame and ScrewProfile work out,
// bit for bit, W sections per step. Every operation is done in the same order on W lanes as on
// a scalar (IEEE arithmetic is the same on a lane; nothing is contracted where the target has
// no FMA); only the angle psi, a chain from section to section, is taken section by section.
// False, with the blocks half written, when some section's screw axis is normal to its plane
// (FillSectionFrame's fall-back): then the caller makes every frame with FillSectionFrame.
// cos_phi and sin_phi must hold n rounded up to a multiple of W entries (kFrameLanes): the
// lanes past n - 1 are worked out and written like the others, and mean nothing.
template <int W>
[[gnu::always_inline]] inline bool FillSectionFrames(const PoseTerms& p, const ProfileConsts& g,
                                                     const double* cos_phi,
                                                     const double* sin_phi, int n, double cos_d,
                                                     double sin_d, double dphi, double z_min,
                                                     double z_max, FrameBlock* out) {
  static_assert(W <= kFrameLanes && kFrameLanes % W == 0, "lanes");
  typedef typename FrameLanes<W>::type V;
  constexpr int C = 4 * W;  // sections per chunk
  const double R00 = p.R[0][0], R01 = p.R[0][1], R02 = p.R[0][2];
  const double R10 = p.R[1][0], R11 = p.R[1][1], R12 = p.R[1][2];
  const double cx = p.R[2][0], cy = p.R[2][1], cz = p.R[2][2];
  const double k = p.kappa;
  const double rc = p.major_radius, rr = p.minor_radius;
  const double slope_pitch = g.slope * g.pitch;
  const double h = g.half, L = g.length;
  const V zero = {}, one = zero + 1.0;
  // per chunk and lane group: u, the terms of the end vertices, the crest's and root's z maps
  V ux_s[C / W], uy_s[C / W], z0c_s[C / W], z1c_s[C / W], z0r_s[C / W], z1r_s[C / W];
  VertexTerms<V> terms_s[C / W];
  double crs_a[C], ok_a[C];
  V phase_s[C / W];
  double prev_ux = 0.0, prev_uy = 0.0, prev_psi = 0.0;
  for (int j0 = 0; j0 < n; j0 += C) {
    const int m = n - j0 < C ? n - j0 : C;  // sections in this chunk
    const int groups = (m + W - 1) / W;
    // lanes whose screw axis is normal to their plane (all bits set), of every group
    decltype(zero < zero) odd = {};
    for (int q = 0; q < groups; ++q) {
      const int j = j0 + q * W;
      FrameBlock& fb = out[FrameBlock::Block(j)];
      const int l0 = FrameBlock::Lane(j);
      auto put = [l0](double* field, const V& v) __attribute__((always_inline)) {
        PutLanes(field, l0, v);
      };
      V co, si;
      __builtin_memcpy(&co, cos_phi + j, sizeof(V));
      __builtin_memcpy(&si, sin_phi + j, sizeof(V));
      const V bx = co * R00 + si * R10, by = co * R01 + si * R11, bz = co * R02 + si * R12;
      put(fb.b_x, bx);
      put(fb.b_y, by);
      put(fb.b_z, bz);
      const V ms = -si;
      const V ax = ms * R00 + co * R10, ay = ms * R01 + co * R11, az = ms * R02 + co * R12;
      V ux = ay, uy = -ax;
      const V sq = ux * ux + uy * uy;
      V nrm;
      LaneSqrt<W>(sq, &nrm);
      const auto tiny = nrm < 1e-12;
      odd |= tiny;
      const V inv_nrm = 1.0 / nrm;
      ux *= inv_nrm;
      uy *= inv_nrm;
      const auto flip = bx * ux + by * uy < 0.0;
      ux = flip ? -ux : ux;
      uy = flip ? -uy : uy;
      ux_s[q] = ux;
      uy_s[q] = uy;
      const V upx = -uy, upy = ux;
      const V m_t = ms * p.tx + co * p.ty, e_t = co * p.tx + si * p.ty;
      const V a_up = ax * upx + ay * upy;
      const V b_u = bx * ux + by * uy, b_up = bx * upx + by * upy;
      const V c_u = cx * ux + cy * uy, c_up = cx * upx + cy * upy;
      // MakeVertexMap for the crest (r = rc) and the root (r = rr)
      const VertexTerms<V> terms{m_t, az, a_up, e_t, b_u, bz, b_up, zero + p.tz, c_u, zero + cz,
                                 c_up};
      terms_s[q] = terms;
      auto vertex_map = [&](double r, FrameBlock::Map* m0, V* z0, V* z1)
                            __attribute__((always_inline)) {
        VertexMapTerms<V> v;
        VertexMapOf(terms, k, r, &v);
        put(m0->d0, v.d0);
        put(m0->d1, v.d1);
        put(m0->rho0, v.rho0);
        put(m0->rho1, v.rho1);
        put(m0->rho2, v.rho2);
        put(m0->z0, v.z0);
        put(m0->z1, v.z1);
        put(m0->z2, v.z2);
        *z0 = v.z0;
        *z1 = v.z1;
      };
      vertex_map(rc, &fb.crest, &z0c_s[q], &z1c_s[q]);
      vertex_map(rr, &fb.root, &z0r_s[q], &z1r_s[q]);
    }
    bool any_odd = false;
    for (int l = 0; l < W; ++l) any_odd |= odd[l] != 0;
    if (any_odd) return false;  // FillSectionFrame's fall-back somewhere: the caller's turn
    // each section's hint from the one before it: the previous lane's u
    for (int q = 0; q < groups; ++q) {
      const V ux = ux_s[q], uy = uy_s[q];
      V px, py;
      for (int l = 0; l < W; ++l) {
        px[l] = l > 0 ? ux[l - 1] : q > 0 ? ux_s[q - 1][W - 1] : prev_ux;
        py[l] = l > 0 ? uy[l - 1] : q > 0 ? uy_s[q - 1][W - 1] : prev_uy;
      }
      const V hc = px * cos_d + py * sin_d, hs = py * cos_d - px * sin_d;
      const V cr = hc * uy - hs * ux, dt = hc * ux + hs * uy;
      V series;
      AsinOverX<V>(cr * cr, &series);
      const V crs = cr * series;
      const V ok = (dt > 0.0) & ((cr < 0.0 ? -cr : cr) < 0.02) ? one : zero;
      __builtin_memcpy(crs_a + q * W, &crs, sizeof(V));
      __builtin_memcpy(ok_a + q * W, &ok, sizeof(V));
    }
    // psi and the screw phase, section by section (as FillSectionFrame with the same hints)
    {
      double* phase_a = reinterpret_cast<double*>(phase_s);
      for (int i = 0; i < m; ++i) {
        const int j = j0 + i;
        double psi;
        if (j > 0 && ok_a[i] != 0.0) {
          psi = WrapPsi((prev_psi - dphi) + crs_a[i]);
        } else {
          psi = std::atan2(uy_s[i / W][i % W], ux_s[i / W][i % W]);
        }
        const double phase = ScrewPhase(p.kappa, p.pitch, psi);
        phase_a[i] = phase;
        prev_psi = psi;
      }
      for (int i = m; i < groups * W; ++i) phase_a[i] = 0.0;
      prev_ux = ux_s[(m - 1) / W][(m - 1) % W];
      prev_uy = uy_s[(m - 1) / W][(m - 1) % W];
    }
    for (int q = 0; q < groups; ++q) {
      const int j = j0 + q * W;
      FrameBlock& fb = out[FrameBlock::Block(j)];
      const int l0 = FrameBlock::Lane(j);
      auto put = [l0](double* field, const V& v) __attribute__((always_inline)) {
        PutLanes(field, l0, v);
      };
      const V phase = phase_s[q];
      put(fb.screw_phase, phase);
      // the end vertices: ScrewVertex at u_ax = 0 and at the length, ProfileRadius's radius
      for (int e = 0; e < 2; ++e) {
        const V u_ax = zero + (e == 0 ? 0.0 : L);
        const V w = u_ax - phase;
        const V qq = w * g.inv_pitch;
        V tr;
        LaneTrunc<W>(qq, &tr);  // ProfileRadius's floor: the truncation, less 1 below it
        const V t = qq - (qq < tr ? tr - 1.0 : tr);
        const V t1 = 1.0 - t;
        const V r = g.major_radius - slope_pitch * (t1 < t ? t1 : t);
        V vr, vz;
        ScrewVertexOf(terms_s[q], k, r, u_ax, &vr, &vz);
        put(e == 0 ? fb.tip_rho : fb.end_rho, vr);
        put(e == 0 ? fb.tip_z : fb.end_z, vz);
      }
      // ScrewProfile's window (the preimage of [z_min, z_max] under the crest and the root
      // map, padded by half a pitch) and MakeGridRange over it; where MakeGridRange's loops
      // would step more than once, the section is left to ScrewProfile (grid 0)
      const V z1c = z1c_s[q], z1r = z1r_s[q], z0c = z0c_s[q], z0r = z0r_s[q];
      const auto win = ((z1c < 0.0 ? -z1c : z1c) > 0.05) & ((z1r < 0.0 ? -z1r : z1r) > 0.05);
      const V inv = 1.0 / (z1c * z1r);
      const V ic = z1r * inv, ir = z1c * inv;
      const V c0 = (z_min - z0c) * ic, c1 = (z_max - z0c) * ic, c2 = (z_min - z0r) * ir,
              c3 = (z_max - z0r) * ir;
      const V mn01 = c1 < c0 ? c1 : c0, mn23 = c3 < c2 ? c3 : c2;
      const V mx01 = c0 < c1 ? c1 : c0, mx23 = c2 < c3 ? c3 : c2;
      const V lo_raw = (mn23 < mn01 ? mn23 : mn01) - h;
      const V hi_raw = (mx01 < mx23 ? mx23 : mx01) + h;
      const V u_lo = win ? (0.0 < lo_raw ? lo_raw : zero) : zero;
      const V u_hi = win ? (hi_raw < L ? hi_raw : zero + L) : zero + L;
      const auto empty_win = win & !(u_lo < u_hi);
      // FloorDiv(u_lo - phase) and CeilDiv(u_hi - phase), in doubles (whole numbers)
      const V xl = u_lo - phase, xh = u_hi - phase;
      const V ql = xl * g.inv_half, qh = xh * g.inv_half;
      V tl, th;
      LaneTrunc<W>(ql, &tl);
      LaneTrunc<W>(qh, &th);
      tl = ql < tl ? tl - 1.0 : tl;
      tl = tl * h > xl ? tl - 1.0 : ((tl + 1.0) * h <= xl ? tl + 1.0 : tl);
      th = qh > th ? th + 1.0 : th;
      th = th * h < xh ? th + 1.0 : ((th - 1.0) * h >= xh ? th - 1.0 : th);
      V m0 = tl;
      const auto below = !(phase + m0 * h >= 0.0);
      m0 = below & (phase + (m0 + 1.0) * h <= 0.0) ? m0 + 1.0 : m0;
      const auto more_lo = below & (phase + (m0 + 1.0) * h <= 0.0);
      const auto sog = phase + m0 * h >= 0.0;
      const V u_start = sog ? phase + m0 * h : zero;
      const auto eog = phase + th * h <= L;
      const V u_end = eog ? phase + th * h : zero + L;
      const auto empty = empty_win | !(u_start < u_end);
      V last = th - 1.0;
      const auto step_last = !eog & (last > m0) & !(phase + last * h < L);
      last = step_last ? last - 1.0 : last;
      const auto more_hi = step_last & (last > m0) & !(phase + last * h < L);
      // usable: an empty window; else no second step at the start, and, unless the grid is
      // empty, none at the end
      const auto usable = empty_win | (!more_lo & (empty | !more_hi));
      put(fb.grid, usable ? one : zero);
      put(fb.grid_empty, empty ? one : zero);
      put(fb.m_first, m0);
      put(fb.m_last, last);
      put(fb.m_end, th);
      put(fb.start_on_grid, sog ? one : zero);
      put(fb.end_on_grid, eog ? one : zero);
      put(fb.u_start, u_start);
      put(fb.u_end, u_end);
    }
  }
  return true;
}

// ScrewVertexOf for one section's frame.
inline void ScrewVertex(const SectionFrame& f, double kappa, double r, double u_ax, double* rho,
                        double* z) {
  ScrewVertexOf(TermsOf(f), kappa, r, u_ax, rho, z);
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

// Slope dr/du on grid interval m (from vertex m to m + 1): crests at even m.
inline double IntervalSlope(long m, double s) { return (m % 2 == 0) ? -s : s; }

// Makes z non-decreasing and works the segment slopes drho/dz out again: where a screw
// profile's z is not (only past ~30 deg of tilt), a rare case.
void SortProfile(const double* rho, double* z, double* drho_dz, int n);

// ScrewProfile's vertices once its grid range g is known, in u order written from the front
// (kBack false) or the back: the grid vertices from the crest and root maps (a
// SectionFrame::VertexMap or a BlockMap) at the screw phase, the ends off the grid given
// ((start_rho, start_z) at u_start, (end_rho, end_z) at u_end), and the flank slopes dr/du;
// with each vertex after the first, the slope drho/dz (0 for a zero-length segment) of the
// segment to the one before it (in the same loop: a second pass over the vertices cost ~3 ns
// per section, most of it fixed); then, where z is not non-decreasing, SortProfile. Sets
// *strict (optional) to whether z is strictly increasing. Returns the vertex count.
template <bool kBack, class Map>
[[gnu::always_inline]] inline int WriteScrewVertices(double phase, const Map& crest,
                                                     const Map& root, const GridRange& g,
                                                     double h, double s, double start_rho,
                                                     double start_z, double end_rho,
                                                     double end_z, double* rho, double* z,
                                                     double* drho_dz, double* slope,
                                                     bool* strict) {
  const int n = g.count();
  constexpr int step = kBack ? -1 : 1;
  int k = kBack ? n - 1 : 0;   // vertex index of the next vertex in u order
  int sk = kBack ? n - 2 : 0;  // segment index of the next segment in u order
  bool sorted = true, is_strict = true;
  double pr = 0.0, pz = 0.0;  // the vertex written last
  // vertex k at (r, zz), and after the first, its segment to the last one: segment k (kBack:
  // the new vertex is its lower end) or k - 1
  auto put = [&](double r, double zz, bool first) __attribute__((always_inline)) {
    rho[k] = r;
    z[k] = zz;
    if (!first) {
      const double dz = kBack ? pz - zz : zz - pz;
      sorted &= dz >= 0.0;
      is_strict &= dz > 0.0;
      drho_dz[kBack ? k : k - 1] = dz > 0.0 ? (kBack ? pr - r : r - pr) / dz : 0.0;
    }
    pr = r;
    pz = zz;
    k += step;
  };
  double r, zz;
  if (g.start_on_grid) {
    (g.m_first % 2 == 0 ? crest : root).Apply(g.u_start, &r, &zz);
  } else {
    r = start_rho;
    zz = start_z;
  }
  put(r, zz, true);
  slope[sk] = IntervalSlope(g.m_first, s);
  sk += step;
  for (long m = g.m_first + 1; m <= g.m_last; ++m) {
    (m % 2 == 0 ? crest : root).Apply(phase + m * h, &r, &zz);
    put(r, zz, false);
    slope[sk] = IntervalSlope(m, s);
    sk += step;
  }
  if (g.end_on_grid) {
    (g.m_end % 2 == 0 ? crest : root).Apply(g.u_end, &r, &zz);
  } else {
    r = end_rho;
    zz = end_z;
  }
  put(r, zz, false);
  if (!sorted) SortProfile(rho, z, drho_dz, n);
  drho_dz[n - 1] = 0.0;
  if (strict != nullptr) *strict = is_strict;
  return n;
}

// The same, in z order: from the back in every sane pose (the screw's axis points out of the
// hole, s_z ~ -h_z, so z falls with u).
template <class Map>
[[gnu::always_inline]] inline int WriteScrewProfile(const ProfileConsts& screw, double phase,
                                                    const Map& crest, const Map& root,
                                                    const GridRange& g, double start_rho,
                                                    double start_z, double end_rho,
                                                    double end_z, double* rho, double* z,
                                                    double* drho_dz, double* slope,
                                                    bool* strict) {
  if (MapZ1(crest) < 0.0) {
    return WriteScrewVertices<true>(phase, crest, root, g, screw.half, screw.slope, start_rho,
                                    start_z, end_rho, end_z, rho, z, drho_dz, slope, strict);
  }
  return WriteScrewVertices<false>(phase, crest, root, g, screw.half, screw.slope, start_rho,
                                   start_z, end_rho, end_z, rho, z, drho_dz, slope, strict);
}

// ScrewProfile for lane l of a FrameBlock, whose grid range is there (grid 1), inline: for the
// axial window FillSectionFrames was given.
[[gnu::always_inline]] inline int BlockScrewProfile(const ProfileConsts& screw,
                                                    const FrameBlock& f, int l, double* rho,
                                                    double* z, double* drho_dz, double* slope,
                                                    bool* strict) {
  if (f.grid_empty[l] != 0.0) return 0;
  GridRange g;
  g.m_first = static_cast<long>(f.m_first[l]);
  g.m_last = static_cast<long>(f.m_last[l]);
  g.m_end = static_cast<long>(f.m_end[l]);
  g.start_on_grid = f.start_on_grid[l] != 0.0;
  g.end_on_grid = f.end_on_grid[l] != 0.0;
  g.u_start = f.u_start[l];
  g.u_end = f.u_end[l];
  return WriteScrewProfile(screw, f.screw_phase[l], BlockMap{&f.crest, l},
                           BlockMap{&f.root, l}, g, f.tip_rho[l], f.tip_z[l], f.end_rho[l],
                           f.end_z[l], rho, z, drho_dz, slope, strict);
}

// Writes the screw's section polyline with z ascending: vertices rho[i], z[i]; per segment i
// (from vertex i to i+1) its slope drho_dz[i] in the section (0 for a zero-length segment) and
// its flank slope slope[i] = dr/du along the screw's own axis (+-s).
// Only the part of the screw whose section may reach the axial window [z_min, z_max] of {h} is
// written (plus the vertices just outside it). z is made non-decreasing (a no-op for tilts
// below ~30 deg; beyond that the profile is no function of z and the model is not meaningful).
// Returns the vertex count (0 when nothing reaches the window). Capacity: MaxProfileVertices.
// strict (optional): set to whether z is strictly increasing (no zero-length segment).
int ScrewProfile(const ThreadGeometry& screw, const SectionFrame& f, double z_min, double z_max,
                 double* rho, double* z, double* drho_dz, double* slope, bool* strict = nullptr);
// The same from the screw's ProfileConsts (the wrench's sections).
int ScrewProfile(const ProfileConsts& screw, const SectionFrame& f, double z_min, double z_max,
                 double* rho, double* z, double* drho_dz, double* slope, bool* strict = nullptr);
// The same for lane l of a FrameBlock (where its grid is 0: BlockScrewProfile otherwise).
int ScrewProfile(const ProfileConsts& screw, const FrameBlock& f, int l, double z_min,
                 double z_max, double* rho, double* z, double* drho_dz, double* slope,
                 bool* strict = nullptr);
#if SCREWSIM_AVX2_KERNEL
// The same two, compiled for avx2-fma (call only where the CPU has it: ThreadKernel()).
int ScrewProfileAvx2(const ProfileConsts& screw, const SectionFrame& f, double z_min,
                     double z_max, double* rho, double* z, double* drho_dz, double* slope,
                     bool* strict = nullptr);
int ScrewProfileAvx2(const ProfileConsts& screw, const FrameBlock& f, int l, double z_min,
                     double z_max, double* rho, double* z, double* drho_dz, double* slope,
                     bool* strict = nullptr);
#endif

// Writes the hole's section polyline at angle phi (kappa phi = lead_phase in [0, p)), z
// ascending, restricted to [max(0, z_min), min(depth, z_max)] extended to the next vertices,
// with the slopes drho_dz of its segments.
// first_label (optional): the grid index m of segment 0, the hole flank between
// z = lead_phase + m p / 2 and the next vertex (segment k is flank first_label + k).
int HoleProfile(const ThreadGeometry& hole, double lead_phase, double z_min, double z_max,
                double* rho, double* z, double* drho_dz, long* first_label = nullptr);

// Upper bound of the vertices either profile function writes for a thread of this length.
inline int MaxProfileVertices(const ThreadGeometry& g) {
  return 2 * static_cast<int>(std::ceil(g.length / g.pitch)) + 8;
}

// ---------------------------------------------------------------------------------------
// Plane sweep. The visitor gets every strip of penetration, in z order:
//   vis.Strip(seg, hseg, za, zb, rs_a, rs_b, rh_a, rh_b)  screw segment seg, hole segment
//        hseg, za < zb, screw radii
//        rs and hole radii rh at both ends, rs >= rh on the strip (equal at a crossing);
//   vis.EndRegion()  after the last strip of a connected region.
// With kGaps, it also writes gaps->seg[j], for every hole segment j it meets, the largest
// d = rs - rh at the ends of the merged breakpoints' strips on that segment, penetrating or
// not (the refinement's clearance per hole flank), and the first and last such j.
// Strip integrals (exact for linear radii), with d = rs - rh, sigma = rs + rh, h = zb - za:
//   area          A   = h (d_a + d_b) / 2
//   int z dA      M_z = h [za (2 d_a + d_b) + zb (d_a + 2 d_b)] / 6
//   int rho dA    M_r = h [sigma_a (2 d_a + d_b) + sigma_b (d_a + 2 d_b)] / 12
// (dmr, optional: the strip's own M_r)
inline void StripMoments(double za, double zb, double rsa, double rsb, double rha, double rhb,
                         double* area, double* mz, double* mr, double* dmr = nullptr) {
  constexpr double kSixth = 1.0 / 6.0, kTwelfth = 1.0 / 12.0;
  const double h = zb - za, da = rsa - rha, db = rsb - rhb;
  const double wa = 2.0 * da + db, wb = da + 2.0 * db;
  const double m_r = kTwelfth * h * ((rsa + rha) * wa + (rsb + rhb) * wb);
  *area += 0.5 * h * (da + db);
  *mz += kSixth * h * (za * wa + zb * wb);
  *mr += m_r;
  if (dmr != nullptr) *dmr = m_r;
}

// A profile as the sweep reads it: n vertices (rho, z), z ascending, segment slopes k.
struct Polyline {
  const double* rho;
  const double* z;
  const double* k;
  int n;
};

struct GapRecord {
  double* seg = nullptr;  // indexed by the hole segment
  int first = -1, last = -1;
};

// kStrict: both profiles' z strictly increasing (no zero-length segment), which spares the
// jumps over zero-length segments; the same strips either way.
template <bool kStrict = false, bool kGaps = false, class Visitor>
[[gnu::always_inline]] inline void SweepPenetration(const Polyline& S, const Polyline& H,
                                                    Visitor& vis, GapRecord* gaps = nullptr) {
  if (S.n < 2 || H.n < 2) return;
  const double z_lo = std::max(S.z[0], H.z[0]);
  const double z_hi = std::min(S.z[S.n - 1], H.z[H.n - 1]);
  if (!(z_lo < z_hi)) return;
  // i, j: the segments of S and H that contain the current z (their upper end is above it)
  int i = 0, j = 0;
  while (i < S.n - 2 && S.z[i + 1] <= z_lo) ++i;
  while (j < H.n - 2 && H.z[j + 1] <= z_lo) ++j;
  double za = z_lo;
  double rsa = S.rho[i] + S.k[i] * (za - S.z[i]);
  double rha = H.rho[j] + H.k[j] * (za - H.z[j]);
  double da = rsa - rha;
  bool open = false;
  double gmax = da;  // kGaps: the largest d on hole segment j so far
  if constexpr (kGaps) gaps->first = j;
  for (;;) {
    const double zs = S.z[i + 1], zh = H.z[j + 1];
    double zb = std::min(zs, zh);
    const bool last = zb >= z_hi;
    if (last) zb = z_hi;
    const bool at_s = zb == zs, at_h = zb == zh;
    const double rsb = at_s ? S.rho[i + 1] : S.rho[i] + S.k[i] * (zb - S.z[i]);
    const double rhb = at_h ? H.rho[j + 1] : H.rho[j] + H.k[j] * (zb - H.z[j]);
    const double db = rsb - rhb;
    if constexpr (kGaps) gmax = std::max(gmax, db);
    if (da > 0.0 || db > 0.0) {
      if (da > 0.0 && db > 0.0) {
        vis.Strip(i, j, za, zb, rsa, rsb, rha, rhb);
        open = true;
      } else if (da > 0.0) {  // leaves the wall inside the strip
        const double w = da / (da - db), zc = za + w * (zb - za), rc = rsa + w * (rsb - rsa);
        if (zc > za) vis.Strip(i, j, za, zc, rsa, rc, rha, rc);
        vis.EndRegion();
        open = false;
      } else {  // enters the wall inside the strip
        const double w = da / (da - db), zc = za + w * (zb - za), rc = rsa + w * (rsb - rsa);
        open = zb > zc;
        if (open) vis.Strip(i, j, zc, zb, rc, rsb, rc, rhb);
      }
    }
    if (last) break;
    za = zb;
    rsa = rsb;
    rha = rhb;
    if constexpr (kStrict) {  // (not last: neither vertex is a profile's end)
      if constexpr (kGaps) {
        if (at_h) {
          gaps->seg[j] = gmax;
          gmax = db;
        }
      }
      i += at_s;
      j += at_h;
      da = db;
      continue;
    }
    if constexpr (kGaps) {
      if (at_h) gaps->seg[j] = gmax;
    }
    // step past the vertex at za; a zero-length (clamped) segment makes the profile jump
    if (at_s && ++i < S.n - 1 && S.z[i + 1] <= za) {
      while (i < S.n - 2 && S.z[i + 1] <= za) ++i;
      rsa = S.rho[i];
    }
    if (at_h && ++j < H.n - 1 && H.z[j + 1] <= za) {
      while (j < H.n - 2 && H.z[j + 1] <= za) ++j;
      rha = H.rho[j];
    }
    da = rsa - rha;
    if constexpr (kGaps) gmax = at_h ? da : std::max(gmax, da);
    if (open && !(da > 0.0)) {  // only after a jump
      vis.EndRegion();
      open = false;
    }
  }
  if (open) vis.EndRegion();
  if constexpr (kGaps) {
    gaps->seg[j] = gmax;
    gaps->last = j;
  }
}

}  // namespace screwsim::thread
