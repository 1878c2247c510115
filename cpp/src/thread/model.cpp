#include "screwsim/thread/model.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace screwsim::thread {

namespace {

std::string Num(double x) {
  std::ostringstream os;
  os.precision(12);
  os << x;
  return os.str();
}

// Lead phase kappa phi of the hole's section at phi in [0, 2 pi), in [0, p).
inline double HolePhase(const ThreadGeometry& hole, double phi) {
  double ph = hole.lead_per_radian() * phi;
  if (ph >= hole.pitch) ph -= hole.pitch;
  return ph;
}

// Smallest region area made a force element (m^2): below it 1 / area, taken for the centroid
// in AddPieceForces, overflows to inf (a subnormal area of 1e-316 m^2 gave a NaN wrench; found
// by fuzzing). Such a region would carry less than k * 1e-250 m^3 of force.
constexpr double kMinPieceArea = 1e-250;

// Index offset of hole flank labels in ThreadData's per-section arrays (labels start at -2;
// the refinement looks up to 3 labels further down).
constexpr int kLabelOffset = 8;

// The refinement is dropped when the elements on flagged flanks carry less than this share of
// the base sections' overlap volume (screwsim.reference.thread_numpy.REFINE_SHARE).
constexpr double kRefineShare = 0.1;

// Turns each penetration region into one force element (paper III-A): its centroid q in {s}
// coordinates (stored as area (q - o), o = -R^T p_HoSo being the same for every section), its
// area, k * volume, and its flank slope: the mean of the screw's slopes over the region's
// facing strips (screw and hole flank of one orientation) weighted by their int rho dA, or
// without such a strip the slope under the centroid (screwsim.reference.thread_numpy.
// penetration says why). The elements
// of many sections are batched, then evaluated by AddPieceForces.
//
// Modes: plain (refine = 1): weight dphi, normal = k dphi mr. Base (a base section when
// refining): the element's weight waits for the refinement, normal = mr, and the hole flank
// label under its centroid and the section are recorded (the flanks' contacts follow from the
// labels; the sweep writes each hole segment's largest penetration, GapRecord). Sub (a refining sub-section): only elements
// on the interval's refined flanks are kept, normal = k (dphi / K) mr.
struct PieceCollector {
  enum Mode { kPlain, kBase, kSub };
  Mode mode = kPlain;
  Vector3 b = Vector3::UnitX(), c = Vector3::UnitZ();  // the section's frame: b, c
  const double* slope = nullptr;  // screw flank slope per segment
  const double* seg_z = nullptr;  // screw vertex z (the segments' ends)
  double stiffness = 0.0;         // k: normal = k weight mr (plain, sub)
  double weight = 0.0;            // plain, sub: the elements' weight in phi
  // per element: area (q - o) (in {s}), area, k * volume (or mr), flank slope
  double *qx = nullptr, *qy = nullptr, *qz = nullptr, *areas = nullptr, *normal = nullptr,
         *g = nullptr;
  int *label = nullptr, *section = nullptr;  // base mode
  int n = 0;
  double volume = 0.0;  // sum of mr * weight (plain, sub)
  // labelling (base, sub): flank m is z in [lam + m half, lam + (m + 1) half]
  double lam = 0.0, half = 0.0;
  long hole_first = 0;  // label of the hole profile's segment 0
  int labels = 0, section_index = 0;
  double* gap_row = nullptr;              // base: per label, the largest penetration
  int* gap_lo = nullptr;  // base: the labels [*gap_lo, *gap_hi] of gap_row that the sweep wrote
  int* gap_hi = nullptr;
  const unsigned char* keep_row = nullptr;  // sub: per label, refined in this interval
  // the region being accumulated
  int first_seg = -1, last_seg = -1, first_hole = 0, last_hole = 0;
  int used_lo = 1 << 30, used_hi = -1;  // base: the labels with a gap (every contact's too)
  const double* hole_z = nullptr;  // the hole profile's vertex z
  // fmr, gmr: the facing strips' sum of mr, and of slope x mr
  double area = 0.0, mz = 0.0, mr = 0.0, fmr = 0.0, gmr = 0.0;

  [[gnu::always_inline]] void Strip(int i, int jh, double za, double zb, double rsa,
                                    double rsb, double rha, double rhb) {
    if (first_seg < 0) {
      first_seg = i;
      first_hole = jh;
    }
    last_seg = i;
    last_hole = jh;
    double dmr;
    StripMoments(za, zb, rsa, rsb, rha, rhb, &area, &mz, &mr, &dmr);
    // facing: both radii rise along the strip, or both fall (the segments' slopes' signs)
    const double w = (rsb > rsa) == (rhb > rha) ? dmr : 0.0;
    fmr += w;
    gmr += slope[i] * w;
  }

  // base: after a section's sweep, which wrote its gaps (GapRecord::seg = gap_row +
  // hole_first + kLabelOffset, indexed by the hole segment: a base section's segments are
  // flanks in [0, labels), ThreadData), the labels it met
  // (every one from first to last: a hole profile's z is strictly increasing, so the sweep
  // steps through its segments one by one)
  void SawGaps(const GapRecord& g) {
    if (g.first < 0) return;
    *gap_lo = static_cast<int>(hole_first + g.first + kLabelOffset);
    *gap_hi = static_cast<int>(hole_first + g.last + kLabelOffset);
    used_lo = std::min(used_lo, *gap_lo);
    used_hi = std::max(used_hi, *gap_hi);
  }

  void EndRegion() {
    if (area > kMinPieceArea && mr > 0.0) {
      long m = -1;
      bool keep = true;
      if (mode != kPlain) {
        // the hole segment under the centroid z_c = mz / area (segment k is flank
        // hole_first + k: floor((z_c - lam) / half) inside the hole's depth)
        int jh = first_hole;
        while (jh < last_hole && hole_z[jh + 1] * area < mz) ++jh;
        m = hole_first + jh + kLabelOffset;
        if (mode == kSub) keep = m >= 0 && m < labels && keep_row[m];
        // (base: the contacts are marked from the elements' labels after the sweeps; a byte
        // store here would make the compiler reload everything)
      }
      if (keep) {
        // area * (q - o) = mr b + mz c; the division waits for the vectorized pass
        const Vector3 aq = mr * b + mz * c;
        qx[n] = aq.x();
        qy[n] = aq.y();
        qz[n] = aq.z();
        areas[n] = area;
        if (fmr > 0.0) {
          g[n] = gmr / fmr;
        } else {  // the segment under the centroid: z_c = mz / area <= seg_z[seg + 1]
          int seg = first_seg;
          while (seg < last_seg && seg_z[seg + 1] * area < mz) ++seg;
          g[n] = slope[seg];
        }
        if (mode == kBase) {
          normal[n] = mr;
          label[n] = static_cast<int>(m);
          section[n] = section_index;
        } else {
          normal[n] = stiffness * weight * mr;  // k * volume
          volume += mr * weight;
        }
        ++n;
      }
    }
    first_seg = -1;
    area = mz = mr = fmr = gmr = 0.0;
  }
};

// Which hole flanks each interval [phi_j, phi_j+1] integrates finely (flag[j * M + m]), from
// the base sections' gaps and contacts: the C++ twin of
// screwsim.reference.thread_numpy.refined_intervals (its docstring says why), in two parts:
//   runs: a flank whose contact starts or ends between two sections (its contact run);
//   gaps: a flank clear at the ends of an interval (at one end where a profile's end leaves it
//         inside) whose extrapolated gap may close inside.
// The gap flags mark no base element (such a flank and its neighbours are clear at both
// sections), so whether the refinement is worth it is known after the runs; the gaps are
// only worked out then. Each also widens the intervals' flagged label ranges [lo[j], hi[j]]
// (hi < lo: none). Labels outside [m_lo, m_hi] have neither a gap nor a contact in any section.
struct RefineFlags {
  int N, M, m_lo, m_hi;
  const double* gap;
  const int *gap_lo, *gap_hi;  // per section: the labels its sweep wrote (the rest: -inf)
  const uint64_t* contact;  // per label, W words: bit j of the label's words = contact at j
  int W;
  const int* count;  // per label: the sections with contact
  unsigned char* flag;
  int *lo, *hi;
  bool any = false;  // some flank flagged

  size_t row(int j) const { return static_cast<size_t>(j) * M; }
  // the largest penetration of label m in section j, -inf where the flank is not in it
  double gap_at(int j, int m) const {
    return m >= gap_lo[j] && m <= gap_hi[j] ? gap[row(j) + m]
                                            : -std::numeric_limits<double>::infinity();
  }
  // label m of a section in [0, N), seen at the unwrapped section i (a turn or two off):
  // label m + 2 floor(i / N) of section i mod N
  int at(int m, int i, int* jj) const {
    int w = 0;
    while (i < 0) i += N, --w;
    while (i >= N) i -= N, ++w;
    *jj = i;
    return m + 2 * w;
  }
  bool contact_at(int j, int m) const {
    return m >= 0 && m < M &&
           ((contact[static_cast<size_t>(m) * W + (j >> 6)] >> (j & 63)) & 1) != 0;
  }
  // m - 1, m or m + 1 in contact at the unwrapped section i
  bool touching(int m, int i) const {
    int jj;
    const int mm = at(m, i, &jj);
    if (!(mm >= 0 && mm < M)) return false;
    return contact_at(jj, mm - 1) || contact_at(jj, mm) || contact_at(jj, mm + 1);
  }
  void set(int i, int m) {
    int jj;
    const int mm = at(m, i, &jj);
    unsigned char* f = flag + row(jj);
    for (int x = std::max(mm - 1, 0); x <= std::min(mm + 1, M - 1); ++x) {
      f[x] = 1;
      any = true;
      lo[jj] = std::min(lo[jj], x);
      hi[jj] = std::max(hi[jj], x);
    }
  }
  // how many sections from the unwrapped section i0 on, in direction step, touch label m
  // (touching), counted up to N / 2 + 1
  int RunLength(int m, int i0, int step) const {
    const int cap = N / 2 + 1;
    if (W != 1) {
      int run = 0;
      while (run < cap && touching(m, i0 + step * run)) ++run;
      return run;
    }
    // one word per label: the sections touching label mm are the bits of
    // near(mm) = c(mm - 1) | c(mm) | c(mm + 1); the run goes through at most one wrap (i0 in
    // [0, N], cap <= N), to label m + 2 (up) or m - 2 (down)
    auto word = [&](int x) { return x >= 0 && x < M ? contact[x] : uint64_t{0}; };
    auto near = [&](int mm) {
      return mm >= 0 && mm < M ? word(mm - 1) | word(mm) | word(mm + 1) : uint64_t{0};
    };
    // the number of consecutive ones of x from bit 0 up
    auto ones_up = [](uint64_t x) { return ~x == 0 ? 64 : __builtin_ctzll(~x); };
    int run;
    if (step > 0) {  // sections i0 .. N - 1 of label m, then 0 .. of label m + 2
      run = i0 < N ? std::min(ones_up(near(m) >> i0), N - i0) : 0;
      if (i0 + run == N && run < cap) run += std::min(ones_up(near(m + 2)), N);
    } else {  // sections i0 .. 0 of label m (i0 < N), then N - 1 .. of label m - 2
      run = std::min(ones_up(BitReverse(near(m)) >> (63 - i0)), i0 + 1);
      if (run == i0 + 1 && run < cap) {
        run += std::min(ones_up(BitReverse(near(m - 2)) >> (64 - N)), N);
      }
    }
    return std::min(run, cap);
  }
  static uint64_t BitReverse(uint64_t x) {
    x = ((x >> 1) & 0x5555555555555555ull) | ((x & 0x5555555555555555ull) << 1);
    x = ((x >> 2) & 0x3333333333333333ull) | ((x & 0x3333333333333333ull) << 2);
    x = ((x >> 4) & 0x0F0F0F0F0F0F0F0Full) | ((x & 0x0F0F0F0F0F0F0F0Full) << 4);
    return __builtin_bswap64(x);
  }
  // label m's contact changes between sections j and j + 1 (label m + 2 at section 0 when
  // j = N - 1), b: whether it touches at the later one: refine the whole run, unless it goes
  // more than half round
  void Run(int j, int m, bool b) {
    const int step = b ? 1 : -1, i0 = b ? j + 1 : j;
    const int run = RunLength(m, i0, step);
    if (run > N / 2) return;  // a long run: its ends are smooth enough
    for (int k = -1; k <= run; ++k) {
      const int i = i0 + step * k;
      set(step == 1 ? i : i - 1, m);
    }
  }
  void Runs() {
    const int a = std::max(0, m_lo - 2), b = std::min(M - 1, m_hi + 2);
    if (b < a) return;
    // (the order of the runs does not matter: each only sets flags and widens ranges)
    if (W == 1) {
      for (int m = a; m <= b; ++m) {
        const uint64_t c = contact[m];
        // a change inside the turn needs a label in contact in some sections but not all;
        // the changes j -> j + 1 (j < N - 1) are the set bits of c ^ (c >> 1)
        if (count[m] != 0 && count[m] != N) {
          uint64_t d = (c ^ (c >> 1)) & ((uint64_t{1} << (N - 1)) - 1);
          for (; d != 0; d &= d - 1) {
            const int j = __builtin_ctzll(d);
            Run(j, m, ((c >> (j + 1)) & 1) != 0);
          }
        }
        // and across the wrap, label m at section N - 1 against label m + 2 at section 0
        const bool next = m + 2 < M && (contact[m + 2] & 1) != 0;
        if (((c >> (N - 1)) & 1) != static_cast<uint64_t>(next)) Run(N - 1, m, next);
      }
      return;
    }
    for (int m = a; m <= b; ++m) {
      if (count[m] == 0 || count[m] == N) continue;
      for (int j = 0; j + 1 < N; ++j) {
        const bool next = contact_at(j + 1, m);
        if (contact_at(j, m) != next) Run(j, m, next);
      }
    }
    for (int m = a; m <= b; ++m) {
      const bool next = contact_at(0, m + 2);
      if (contact_at(N - 1, m) != next) Run(N - 1, m, next);
    }
  }
  void Gaps() {
    const double ninf = -std::numeric_limits<double>::infinity();
    const int a = std::max(0, m_lo - 2), b = std::min(M - 1, m_hi + 2);
    for (int j = 0; j < N; ++j) {
      // the rows of sections j - 1 .. j + 2 and their label shifts relative to section j
      const int jr = (j + 1) % N, sr = j == N - 1 ? 2 : 0;
      const int jp = j == 0 ? N - 1 : j - 1, sp = j == 0 ? -2 : 0;
      const int jn = (j + 2) % N, sn = j + 2 >= N ? 2 : 0;
      for (int m = a; m <= b; ++m) {
        const int mr = m + sr;
        if (contact_at(j, m) || contact_at(jr, mr)) continue;
        // clear at both ends: a contact narrower than the spacing? (the gap extrapolated
        // from the neighbouring sections reaches zero; a flank that a profile's end leaves
        // inside the interval has a gap at one end only, and its trend comes from the
        // neighbouring section on that side)
        const double gl = gap_at(j, m), gr = gap_at(jr, mr);
        const bool fl = gl > ninf, fr = gr > ninf;
        if (!(fl || fr)) continue;
        double slope = fl && fr ? std::abs(gr - gl) : 0.0;
        const int mp = m + sp, mn = m + sn;
        const double gp = gap_at(jp, mp), gn = gap_at(jn, mn);
        if (fl && gp > ninf) slope = std::max(slope, std::abs(gl - gp));
        if (fr && gn > ninf) slope = std::max(slope, std::abs(gn - gr));
        if (!(std::max(gl, gr) + slope > 0.0)) continue;
        if (touching(m, j) || touching(m, j + 1)) continue;
        set(j, m);
      }
    }
  }
};

// Sums of the forces of a batch of pieces, in {s} coordinates.
struct ForceSums {
  Vector3 force = Vector3::Zero(), torque = Vector3::Zero();
  Vector3 normal = Vector3::Zero(), friction = Vector3::Zero();
  double normal_sum = 0.0, friction_sum = 0.0, radius_moment = 0.0;
  int pieces = 0;
};

// What AddPieceForces needs besides the pieces (model.hpp).
struct ForceParams {
  double kappa, mu, v_slip2, damping;
  double s2, kappa2_s2;  // the screw's flank slope squared, and times kappa^2
  bool moving;  // the twist is non-zero (else there is neither friction nor damping)
  Vector3 v_s, w_s, o;  // twist of {s} and o = -R^T p_HoSo, in {s} coordinates
};

// A batch of elements: n of them from these arrays.
struct PieceBatch {
  const double *qx, *qy, *qz, *areas, *g, *normal;
  int n;
};

// Running sums of W pieces at a time (lanes summed at the end).
template <int W>
struct LaneSums {
  using P = Eigen::Array<double, W, 1>;
  P nx = P::Zero(), ny = P::Zero(), nz = P::Zero();  // normal force
  P fx = P::Zero(), fy = P::Zero(), fz = P::Zero();  // friction force
  P tx = P::Zero(), ty = P::Zero(), tz = P::Zero();  // torque of both
  P normal = P::Zero(), friction = P::Zero(), radius = P::Zero();
};

// The forces of pieces [i, i + W) (model.hpp), in one pass over W pieces at once: Eigen's
// fixed-size packets (SSE2 or NEON for W = 2), so the square roots and divisions of two
// pieces proceed together and nothing is stored in between. Everything in {s} coordinates.
template <int W>
[[gnu::always_inline]] inline void PieceForces(const PieceBatch& c, int i, const ForceParams& fp,
                                               LaneSums<W>* acc) {
  using P = Eigen::Array<double, W, 1>;
  using CMap = Eigen::Map<const P>;
  const double kappa = fp.kappa;
  const P g = CMap(c.g + i);
  P N = CMap(c.normal + i);
  const P inv_area = CMap(c.areas + i).inverse();
  const P x = CMap(c.qx + i) * inv_area + fp.o.x();
  const P y = CMap(c.qy + i) * inv_area + fp.o.y();
  const P z = CMap(c.qz + i) * inv_area + fp.o.z();
  // n ~ e_r + g (kappa / r) e_theta - g e_u; times r^2:
  //   m = (r x - g kappa y, r y + g kappa x, -g r^2),  |m|^2 = r^2 (r^2 (1 + g^2) + g^2 kappa^2)
  // The normal force is N m / |m_s|, m_s the m of a slope +-s: N along the unit normal on one
  // flank (g = +-s), and across a root (|g| < s) the sum of the parts' forces on either flank,
  // shorter than N (the reference's scale).
  const P r = (x.square() + y.square()).max(1e-300).sqrt();
  const P r2 = r.square(), kg = kappa * g;
  const P mx = r * x - kg * y, my = r * y + kg * x, mz = -g * r2;
  const P inv_s = (r2 * (r2 * (1.0 + fp.s2) + fp.kappa2_s2)).rsqrt();
  if (!fp.moving) {
    // normal forces -N m / |m_s| and their moments q x f
    const P Nn = N * inv_s;
    acc->nx -= Nn * mx;
    acc->ny -= Nn * my;
    acc->nz -= Nn * mz;
    acc->tx -= Nn * (y * mz - z * my);
    acc->ty -= Nn * (z * mx - x * mz);
    acc->tz -= Nn * (x * my - y * mx);
    acc->normal += N;
    acc->radius += N * r;
    return;
  }
  const P len2 = r2 * (r2 * (1.0 + g.square()) + kg.square());  // |m|^2
  // velocity of the screw at q relative to the hole, and its part along m
  P vx = fp.v_s.x() + fp.w_s.y() * z - fp.w_s.z() * y;
  P vy = fp.v_s.y() + fp.w_s.z() * x - fp.w_s.x() * z;
  P vz = fp.v_s.z() + fp.w_s.x() * y - fp.w_s.y() * x;
  const P vm = vx * mx + vy * my + vz * mz;  // v . m = |m| v_n (v_n > 0: into the wall)
  // Hunt-Crossley damping: N = k V (1 + d v_n), never pulling
  if (fp.damping > 0.0) N = (N * (1.0 + fp.damping * vm * len2.rsqrt())).max(0.0);
  // the force: normal -N m / |m_s|, friction -cf v_t with the tangential velocity v_t and
  // cf = mu N / sqrt(|v_t|^2 + v_slip^2)
  const P Nn = N * inv_s;
  P ex = -Nn * mx, ey = -Nn * my, ez = -Nn * mz;
  acc->nx += ex;
  acc->ny += ey;
  acc->nz += ez;
  acc->normal += N;
  acc->radius += N * r;
  if (fp.mu > 0.0) {
    const P c = vm / len2;  // v_t = v - (v . m) m / |m|^2
    vx -= c * mx;
    vy -= c * my;
    vz -= c * mz;
    const P vt2 = vx.square() + vy.square() + vz.square();
    const P cf = fp.mu * N * (vt2 + fp.v_slip2).rsqrt();
    const P gx = -cf * vx, gy = -cf * vy, gz = -cf * vz;
    acc->fx += gx;
    acc->fy += gy;
    acc->fz += gz;
    acc->friction += cf * vt2.sqrt();
    ex += gx;
    ey += gy;
    ez += gz;
  }
  // their moments q x f
  acc->tx += y * ez - z * ey;
  acc->ty += z * ex - x * ez;
  acc->tz += x * ey - y * ex;
}

template <int W>
void AddLanes(const LaneSums<W>& a, ForceSums* sums) {
  const Vector3 normal(a.nx.sum(), a.ny.sum(), a.nz.sum());
  const Vector3 friction(a.fx.sum(), a.fy.sum(), a.fz.sum());
  sums->normal += normal;
  sums->friction += friction;
  sums->force += normal + friction;
  sums->torque += Vector3(a.tx.sum(), a.ty.sum(), a.tz.sum());
  sums->normal_sum += a.normal.sum();
  sums->friction_sum += a.friction.sum();
  sums->radius_moment += a.radius.sum();
}

// The forces of the batched pieces [0, n), two at a time.
[[gnu::always_inline]] inline void AddPieceForcesBody(const PieceBatch& c, const ForceParams& fp,
                                                      ForceSums* sums) {
  const int n = c.n;
  if (n == 0) return;
  LaneSums<2> pairs;
  int i = 0;
  for (; i + 2 <= n; i += 2) PieceForces(c, i, fp, &pairs);
  AddLanes(pairs, sums);
  if (i < n) {
    LaneSums<1> last;
    PieceForces(c, i, fp, &last);
    AddLanes(last, sums);
  }
  sums->pieces += n;
}

void AddPieceForces(const PieceBatch& c, const ForceParams& fp, ForceSums* sums) {
  AddPieceForcesBody(c, fp, sums);
}

#if SCREWSIM_AVX2_KERNEL
SCREWSIM_TARGET_AVX2 void AddPieceForcesAvx2(const PieceBatch& c, const ForceParams& fp,
                                           ForceSums* sums) {
  AddPieceForcesBody(c, fp, sums);
}
#endif

// The kernel's AddPieceForces.
template <bool kAvx2>
[[gnu::always_inline]] inline void AddForces(const PieceBatch& c, const ForceParams& fp,
                                             ForceSums* sums) {
#if SCREWSIM_AVX2_KERNEL
  if constexpr (kAvx2) {
    AddPieceForcesAvx2(c, fp, sums);
    return;
  }
#endif
  AddPieceForces(c, fp, sums);
}

#if SCREWSIM_AVX2_KERNEL
// BlockScrewProfile for the avx2-fma kernel, a function of its own: GCC inlines no function
// compiled for AVX2 into the kernel's templates, which are compiled for no target. (The
// baseline kernel inlines BlockScrewProfile: on an AMD EPYC the call cost 0.02-0.05 us of a
// 2-thread wrench, and inlined the sweep was no slower per thread.)
[[gnu::noinline]] SCREWSIM_TARGET_AVX2 int FramedProfileAvx2(const ProfileConsts& screw,
                                                             const FrameBlock& f, int l,
                                                             double* rho, double* z,
                                                             double* drho_dz, double* slope,
                                                             bool* strict) {
  return BlockScrewProfile(screw, f, l, rho, z, drho_dz, slope, strict);
}
#endif

// The kernel's ScrewProfile.
template <bool kAvx2>
[[gnu::always_inline]] inline int KernelScrewProfile(const ProfileConsts& screw,
                                                     const SectionFrame& f, double z_min,
                                                     double z_max, double* rho, double* z,
                                                     double* drho_dz, double* slope,
                                                     bool* strict) {
#if SCREWSIM_AVX2_KERNEL
  if constexpr (kAvx2) {
    return ScrewProfileAvx2(screw, f, z_min, z_max, rho, z, drho_dz, slope, strict);
  }
#endif
  return ScrewProfile(screw, f, z_min, z_max, rho, z, drho_dz, slope, strict);
}

// The kernel's ScrewProfile of base section lane l of a block (for the axial window the
// blocks were made for).
template <bool kAvx2>
[[gnu::always_inline]] inline int KernelScrewProfile(const ProfileConsts& screw,
                                                     const FrameBlock& f, int l, double z_min,
                                                     double z_max, double* rho, double* z,
                                                     double* drho_dz, double* slope,
                                                     bool* strict) {
  if (f.grid[l] != 0.0) {
#if SCREWSIM_AVX2_KERNEL
    if constexpr (kAvx2) return FramedProfileAvx2(screw, f, l, rho, z, drho_dz, slope, strict);
#endif
    return BlockScrewProfile(screw, f, l, rho, z, drho_dz, slope, strict);
  }
#if SCREWSIM_AVX2_KERNEL
  if constexpr (kAvx2) {
    return ScrewProfileAvx2(screw, f, l, z_min, z_max, rho, z, drho_dz, slope, strict);
  }
#endif
  return ScrewProfile(screw, f, l, z_min, z_max, rho, z, drho_dz, slope, strict);
}

// Records each region's polygon, area and centroid (for CalcThreadSection).
struct RegionRecorder {
  ThreadSection* out;
  std::vector<double> top_r, top_z, bot_r, bot_z;
  double area = 0.0, mz = 0.0, mr = 0.0;

  void Strip(int, int, double za, double zb, double rsa, double rsb, double rha, double rhb) {
    if (top_r.empty()) {
      top_r.push_back(rsa);
      top_z.push_back(za);
      bot_r.push_back(rha);
      bot_z.push_back(za);
    }
    top_r.push_back(rsb);
    top_z.push_back(zb);
    bot_r.push_back(rhb);
    bot_z.push_back(zb);
    StripMoments(za, zb, rsa, rsb, rha, rhb, &area, &mz, &mr);
  }

  void EndRegion() {
    if (top_r.empty()) return;
    if (area > 0.0) {
      for (size_t k = 0; k < top_r.size(); ++k) {
        out->region_rho.push_back(top_r[k]);
        out->region_z.push_back(top_z[k]);
      }
      const size_t nb = bot_r.size();
      for (size_t k = nb; k-- > 0;) {
        const bool shared = (k == nb - 1 || k == 0) && bot_r[k] == top_r[k] && bot_z[k] == top_z[k];
        if (shared) continue;
        out->region_rho.push_back(bot_r[k]);
        out->region_z.push_back(bot_z[k]);
      }
      out->region_start.push_back(static_cast<int>(out->region_rho.size()));
      out->region_area.push_back(area);
      out->region_rho_c.push_back(mr / area);
      out->region_z_c.push_back(mz / area);
      out->overlap_area += area;
    }
    top_r.clear();
    top_z.clear();
    bot_r.clear();
    bot_z.clear();
    area = mz = mr = 0.0;
  }
};

}  // namespace

ThreadModel::ThreadModel(const ThreadGeometry& screw, const ThreadGeometry& hole,
                         const ThreadSettings& settings)
    : screw_(screw), hole_(hole), settings_(settings), screw_consts_(screw),
      hole_consts_(hole) {
  ValidateThreadGeometry(screw, "screw");
  ValidateThreadGeometry(hole, "hole");
  if (!(std::abs(hole.pitch - screw.pitch) <= 1e-9 * screw.pitch)) {
    throw std::invalid_argument("hole.pitch must equal screw.pitch=" + Num(screw.pitch) +
                                ", got " + Num(hole.pitch));
  }
  if (!(hole.minor_radius > screw.minor_radius && hole.minor_radius < screw.major_radius)) {
    throw std::invalid_argument("hole.minor_radius must be in (screw.minor_radius=" +
                                Num(screw.minor_radius) + ", screw.major_radius=" +
                                Num(screw.major_radius) + "), got " + Num(hole.minor_radius));
  }
  if (!(hole.major_radius > screw.major_radius)) {
    throw std::invalid_argument("hole.major_radius must exceed screw.major_radius=" +
                                Num(screw.major_radius) + ", got " + Num(hole.major_radius));
  }
  if (!(std::isfinite(settings.stiffness) && settings.stiffness > 0.0)) {
    throw std::invalid_argument("stiffness must be a finite number > 0, got " +
                                Num(settings.stiffness));
  }
  if (!(std::isfinite(settings.friction) && settings.friction >= 0.0 &&
        settings.friction <= 10.0)) {
    throw std::invalid_argument("friction must be a finite number in [0, 10], got " +
                                Num(settings.friction));
  }
  if (!(std::isfinite(settings.damping) && settings.damping >= 0.0)) {
    throw std::invalid_argument("damping must be a finite number >= 0, got " +
                                Num(settings.damping));
  }
  if (!(std::isfinite(settings.slip_velocity) && settings.slip_velocity > 0.0)) {
    throw std::invalid_argument("slip_velocity must be a finite number > 0, got " +
                                Num(settings.slip_velocity));
  }
  if (settings.sections < 1 || settings.sections > 100000) {
    throw std::invalid_argument("sections must be an integer in [1, 100000], got " +
                                std::to_string(settings.sections));
  }
  if (settings.refine < 1 || settings.refine > 64) {
    throw std::invalid_argument("refine must be an integer in [1, 64], got " +
                                std::to_string(settings.refine));
  }
  if (!(std::isfinite(settings.elastic_modulus) && settings.elastic_modulus > 0.0)) {
    throw std::invalid_argument("elastic_modulus must be a finite number > 0, got " +
                                Num(settings.elastic_modulus));
  }
  part_outer_radius_ = settings.part_outer_radius == 0.0
                           ? kPartOuterScale * screw.major_radius
                           : settings.part_outer_radius;
  if (!(std::isfinite(part_outer_radius_) && part_outer_radius_ > hole.major_radius)) {
    throw std::invalid_argument("part_outer_radius must be 0 or a finite number > "
                                "hole.major_radius=" + Num(hole.major_radius) + ", got " +
                                Num(settings.part_outer_radius));
  }
  {  // the series-spring areas (compliance.hpp)
    const double d2 = screw.major_radius + screw.minor_radius, d3 = 2.0 * screw.minor_radius;
    shank_area_ = 0.25 * kPi * 0.25 * (d2 + d3) * (d2 + d3);
    const double r2h = 0.5 * (hole.major_radius + hole.minor_radius);
    part_area_ = kPi * (part_outer_radius_ * part_outer_radius_ - r2h * r2h);
    series_compliance_ = 1.0 / (settings.elastic_modulus * shank_area_) +
                         1.0 / (settings.elastic_modulus * part_area_);
  }
  // (padded for FillSectionFrames' lanes: the sections past the last repeat its angle)
  cos_phi_.resize(settings.sections + kFrameLanes - 1);
  sin_phi_.resize(settings.sections + kFrameLanes - 1);
  hole_phase_.resize(settings.sections);
  for (int j = 0; j < settings.sections; ++j) {
    cos_phi_[j] = std::cos(section_angle(j));
    sin_phi_[j] = std::sin(section_angle(j));
    hole_phase_[j] = HolePhase(hole, section_angle(j));
  }
  for (size_t j = settings.sections; j < cos_phi_.size(); ++j) {
    cos_phi_[j] = cos_phi_[settings.sections - 1];
    sin_phi_[j] = sin_phi_[settings.sections - 1];
  }
  hole_stride_ = MaxProfileVertices(hole);
  const size_t total = static_cast<size_t>(settings.sections) * hole_stride_;
  if (total <= kMaxStoredHoleVertices) {
    hole_rho_.resize(total);
    hole_z_.resize(total);
    hole_k_.resize(total);
    hole_count_.resize(settings.sections);
    hole_first_.resize(settings.sections);
    const double inf = std::numeric_limits<double>::infinity();
    for (int j = 0; j < settings.sections; ++j) {
      const size_t o = static_cast<size_t>(j) * hole_stride_;
      hole_count_[j] = HoleProfile(hole, hole_phase_[j], -inf, inf,
                                   hole_rho_.data() + o, hole_z_.data() + o,
                                   hole_k_.data() + o, &hole_first_[j]);
    }
  }
}

double ThreadModel::axial_free_play() const {
  // Axial gap between facing flanks at radius r in [c2_h, c1]:
  //   g(r) = (c1_h - r) / s_h - (c1 - r) / s,  linear in r, so smallest at an end.
  const double s = screw_.flank_slope(), sh = hole_.flank_slope();
  auto gap = [&](double r) {
    return (hole_.major_radius - r) / sh - (screw_.major_radius - r) / s;
  };
  return std::min(gap(hole_.minor_radius), gap(screw_.major_radius));
}

ThreadData::ThreadData(const ThreadModel& model) {
  const int ns = MaxProfileVertices(model.screw()), nh = MaxProfileVertices(model.hole());
  screw_rho.resize(ns);
  screw_z.resize(ns);
  screw_k.resize(ns);
  screw_slope.resize(ns);
  hole_rho.resize(nh);
  hole_z.resize(nh);
  hole_k.resize(nh);
  // a section has fewer pieces than merged breakpoints
  // pieces of up to ~16 sections per batch (a section has fewer pieces than ns + nh)
  piece_capacity = std::max(512, ns + nh);
  frames.resize(model.sections());
  frame_blocks.resize((model.sections() + kFrameLanes - 1) / kFrameLanes);
  for (auto* v : {&piece_qx, &piece_qy, &piece_qz, &piece_area, &piece_normal, &piece_slope}) {
    v->resize(piece_capacity);
  }
  if (model.refine() > 1 || model.settings().compliance) {
    // (with the compliance, the plain elements of every section wait here for their scales;
    // a section has fewer elements than ns + nh, one more section's worth to spare)
    base_capacity = (model.sections() + 1) * (ns + nh);
    for (auto* v : {&base_qx, &base_qy, &base_qz, &base_area, &base_mr, &base_slope}) {
      v->resize(base_capacity);
    }
  }
  if (model.settings().compliance) {
    compliance_nodes_max =
        static_cast<int>(std::ceil(model.hole().length / model.compliance_node_spacing())) + 1;
    for (auto* v : {&node_load, &node_diag, &node_off, &node_u, &node_scratch}) {
      v->assign(compliance_nodes_max + 2, 0.0);
    }
    compliance_drop.resize(base_capacity);
  }
  turn_load.assign(static_cast<size_t>(std::ceil(model.hole().length / model.hole().pitch)),
                   0.0);
  if (model.refine() > 1) {
    const int N = model.sections();
    base_label.resize(base_capacity);
    base_section.resize(base_capacity);
    labels = 2 * static_cast<int>(std::ceil(model.hole().length / model.hole().pitch)) +
             2 * kLabelOffset + 4;
    gap.resize(static_cast<size_t>(N) * labels);
    gap_lo.resize(N);
    gap_hi.resize(N);
    contact_words = (N + 63) / 64;
    contact.resize(static_cast<size_t>(contact_words) * labels);
    flag.resize(static_cast<size_t>(N) * labels);
    contact_count.resize(labels);
    flag_lo.resize(N);
    flag_hi.resize(N);
  }
}

namespace {

// The base sections' frames, all of them before the sweeps, with the screw profiles' end
// vertices and grid ranges, into blocks (FillSectionFrames): W sections per step, 4 with AVX
// where the CPU has it (every CPU the mujoco wheel runs on), else 2 (SSE2); the same bits
// either way. Or, where some section's screw axis is normal to its plane (false), into frames
// by FillSectionFrame one at a time with the same hints, as FillSectionFrames would have them.
// A function of its own, not inlined into the kernel, so the kernel's sweep loops compile the
// same whatever the frames' code.
template <int W>
[[gnu::always_inline]] inline bool BaseFramesBody(const ThreadModel& model, const PoseTerms& pose,
                                                  FrameBlock* blocks, SectionFrame* frames) {
  const int N = model.sections();
  const double dphi = kTwoPi / N;
  const double cos_d = model.cos_phi(N > 1 ? 1 : 0), sin_d = model.sin_phi(N > 1 ? 1 : 0);
  if (FillSectionFrames<W>(pose, model.screw_consts(), model.cos_phis(), model.sin_phis(), N,
                           cos_d, sin_d, dphi, 0.0, model.hole().length, blocks)) {
    return true;
  }
  PhaseHint hint;
  for (int j = 0; j < N; ++j) {
    SectionFrame& f = frames[j];
    FillSectionFrame(pose, model.cos_phi(j), model.sin_phi(j), j > 0 ? &hint : nullptr, &f);
    hint.angle = f.psi - dphi;
    hint.cos = f.u_x * cos_d + f.u_y * sin_d;
    hint.sin = f.u_y * cos_d - f.u_x * sin_d;
  }
  return false;
}

[[gnu::noinline]] bool BaseFrames(const ThreadModel& model, const PoseTerms& pose,
                                  FrameBlock* blocks, SectionFrame* frames) {
  return BaseFramesBody<2>(model, pose, blocks, frames);
}
#if SCREWSIM_AVX2_KERNEL
// (AVX without FMA: each lane computed as SSE2 computes it)
[[gnu::noinline]] __attribute__((target("avx"))) bool BaseFramesAvx(const ThreadModel& model,
                                                                    const PoseTerms& pose,
                                                                    FrameBlock* blocks,
                                                                    SectionFrame* frames) {
  return BaseFramesBody<4>(model, pose, blocks, frames);
}
[[gnu::noinline]] SCREWSIM_TARGET_AVX2 bool BaseFramesAvx2(const ThreadModel& model,
                                                           const PoseTerms& pose,
                                                           FrameBlock* blocks,
                                                           SectionFrame* frames) {
  return BaseFramesBody<4>(model, pose, blocks, frames);
}

bool CpuHasAvx() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx");
}
#else
bool CpuHasAvx() { return false; }
#endif

// The baseline kernel's lanes for the frames (SetThreadFrameLanes).
std::atomic<int>& FrameLanesChoice() {
  static std::atomic<int> lanes(CpuHasAvx() ? 4 : 2);
  return lanes;
}

template <bool kAvx2>
[[gnu::always_inline]] inline bool KernelBaseFrames(const ThreadModel& model,
                                                    const PoseTerms& pose, FrameBlock* blocks,
                                                    SectionFrame* frames) {
#if SCREWSIM_AVX2_KERNEL
  if constexpr (kAvx2) return BaseFramesAvx2(model, pose, blocks, frames);
  if (FrameLanesChoice().load(std::memory_order_relaxed) == 4) {
    return BaseFramesAvx(model, pose, blocks, frames);
  }
#endif
  return BaseFrames(model, pose, blocks, frames);
}

// CalcThreadWrench's body, compiled once per kernel (kAvx2: for avx2-fma; section.hpp).
template <bool kAvx2>
[[gnu::always_inline]] inline void WrenchKernel(const ThreadModel& model, const Isometry3& X_hs,
                                                const Vector6& V_hs, ThreadData* data,
                                                ThreadWrench* out) {
  const ThreadGeometry& screw = model.screw();
  const ThreadGeometry& hole = model.hole();
  const ThreadSettings& set = model.settings();
  const Matrix3& R = X_hs.linear();
  const int N = model.sections();
  const int K = model.refine();
  const double dphi = kTwoPi / N;
  const bool refining = K > 1;
  out->refined_intervals = 0;

  ForceParams fp;
  fp.kappa = screw.lead_per_radian();
  fp.mu = set.friction;
  fp.v_slip2 = set.slip_velocity * set.slip_velocity;
  fp.damping = set.damping;
  fp.s2 = screw.flank_slope() * screw.flank_slope();
  fp.kappa2_s2 = fp.kappa * fp.kappa * fp.s2;
  fp.v_s = R.transpose() * V_hs.head<3>();
  fp.w_s = R.transpose() * V_hs.tail<3>();
  fp.o = -(R.transpose() * X_hs.translation());
  fp.moving = (fp.mu > 0.0 || fp.damping > 0.0) &&
              (fp.v_s.squaredNorm() > 0.0 || fp.w_s.squaredNorm() > 0.0);

  ForceSums sums;
  // the compliance (compliance.hpp): the elements' frame; plain elements wait for the solve
  const bool comp = set.compliance, record = data->record_turns;
  out->elastic_shift = 0.0;
  data->compliance_nodes = 0;
  if (record) std::fill(data->turn_load.begin(), data->turn_load.end(), 0.0);
  internal::ComplianceFrame cf{fp.o, Vector3(R(2, 0), R(2, 1), R(2, 2)), X_hs.translation().z(),
                               fp.kappa, fp.s2, fp.kappa2_s2};
  int capacity = data->piece_capacity;
  // the batch buffers (plain elements, and the sub-sections' when refining)
  PieceCollector pc;
  auto use_batch = [&](PieceCollector* c) {
    c->qx = data->piece_qx.data();
    c->qy = data->piece_qy.data();
    c->qz = data->piece_qz.data();
    c->areas = data->piece_area.data();
    c->normal = data->piece_normal.data();
    c->g = data->piece_slope.data();
  };
  // the base buffers (the refined sections' base elements, or every plain element waiting
  // for the compliance's solve)
  auto use_base = [&](PieceCollector* c) {
    c->qx = data->base_qx.data();
    c->qy = data->base_qy.data();
    c->qz = data->base_qz.data();
    c->areas = data->base_area.data();
    c->normal = data->base_mr.data();
    c->g = data->base_slope.data();
  };
  auto flush = [&](PieceCollector* c) {
    if (comp || record) {
      const internal::ElementArrays e{c->qx, c->qy, c->qz, c->areas, c->g, c->normal, c->n};
      if (comp && c->mode == PieceCollector::kPlain) internal::SolveCompliance(model, cf, e, 1.0, data);
      internal::ApplyCompliance(model, cf, e, comp, data, out);
    }
    AddForces<kAvx2>(PieceBatch{c->qx, c->qy, c->qz, c->areas, c->g, c->normal, c->n}, fp, &sums);
    c->n = 0;
  };
  pc.slope = data->screw_slope.data();
  pc.seg_z = data->screw_z.data();
  pc.half = 0.5 * hole.pitch;
  pc.stiffness = set.stiffness;
  const int M = data->labels;
  pc.labels = M;
  if (refining) {
    pc.mode = PieceCollector::kBase;
    use_base(&pc);
    pc.label = data->base_label.data();
    pc.section = data->base_section.data();
    std::fill(data->contact.begin(), data->contact.end(), uint64_t{0});
    std::fill(data->contact_count.begin(), data->contact_count.end(), 0);
  } else {
    pc.mode = PieceCollector::kPlain;
    pc.weight = dphi;
    use_batch(&pc);
    if (comp) {  // every section's elements, then the solve and one flush
      use_base(&pc);
      capacity = data->base_capacity;
    }
  }

  double* sr = data->screw_rho.data();
  double* sz = data->screw_z.data();
  double* sk = data->screw_k.data();
  double* slope = data->screw_slope.data();
  double* hr = data->hole_rho.data();
  double* hz = data->hole_z.data();
  double* hk = data->hole_k.data();
  // The base sections' frames first, all of them: they depend on each other only through the
  // short chain of phase hints (each guesses its screw phase from the previous one, turned by
  // the spacing), so the CPU overlaps their chains of divisions and square roots.
  const PoseTerms pose(screw, X_hs);
  SectionFrame* frames = data->frames.data();
  FrameBlock* blocks = data->frame_blocks.data();
  const bool in_blocks = KernelBaseFrames<kAvx2>(model, pose, blocks, frames);
  pc.c = Vector3(pose.R[2][0], pose.R[2][1], pose.R[2][2]);  // every section's c = R^T h_z
  const bool stored_holes = model.stores_hole_sections();
  const ProfileConsts &screw_c = model.screw_consts(), &hole_c = model.hole_consts();
  // one section, once its screw profile is written (ns vertices, strict: z strictly
  // increasing; frame_b: its frame's b): the hole's profile and the sweep
  // stored: the base section's index when the model stores its hole profile, else -1
  // (inlined into both of its loops: a call cost ~40 instructions per section)
  auto run_section = [&](int ns, bool strict, const Vector3& frame_b, double lam, int stored)
                         __attribute__((always_inline)) {
    if (ns < 2) return;
    long first = 0;
    int nh;
    const double *h_rho = hr, *h_z = hz, *h_k = hk;
    if (stored >= 0) {  // a base section: the stored profile, from just above the screw
      int n_full = 0;
      model.hole_section(stored, &h_rho, &h_z, &h_k, &n_full, &first);
      nh = n_full;
      if (sz[0] > 0.0 && sz[0] < hole_c.length) {
        // The screw starts inside the hole (past its depth nothing overlaps and the sweep
        // returns at once; below it the truncation stays in range). The stored vertex k >= 1
        // is grid vertex first + k, at z = lam + (first + k) p / 2, and the sweep reads only
        // from the segment under sz[0] to the screw's end: start two vertices below the
        // truncated estimate of that segment (rounding may put it a vertex off) and let the
        // sweep walk on, for the strips and labels of the whole profile. A branch, not a
        // clamp: where the screw starts near the entry, the sweep need not wait for it.
        const int at = static_cast<int>((sz[0] - lam) * hole_c.inv_half) - static_cast<int>(first);
        if (at > 2) {
          const int start = std::min(at - 2, n_full - 2);
          h_rho += start;
          h_z += start;
          h_k += start;
          nh -= start;
          first += start;
        }
      }
    } else {
      nh = HoleProfile(hole, lam, sz[0], sz[ns - 1], hr, hz, hk, &first);
    }
    if (nh < 2) return;
    if (pc.mode != PieceCollector::kBase) {
      // room for this section's elements (fewer than its profiles' vertices in the window:
      // the screw's, and at most (b - a) / half + 3 of the hole's, counted so whether the
      // hole's profile is stored or not, for the same batches and so the same bits)
      const double a = std::max(0.0, sz[0]), b = std::min(hole_c.length, sz[ns - 1]);
      const int nh_window = static_cast<int>((b - a) * hole_c.inv_half) + 4;
      if (pc.n + ns + nh_window > capacity) flush(&pc);
    }
    pc.b = frame_b;
    pc.lam = lam;
    pc.hole_first = first;
    pc.hole_z = h_z;
    GapRecord gaps;
    if (pc.gap_row != nullptr) gaps.seg = pc.gap_row + first + kLabelOffset;
    // (the hole's profiles are strictly increasing: grid vertices, ends strictly outside)
    const Polyline S{sr, sz, sk, ns}, H{h_rho, h_z, h_k, nh};
    if (gaps.seg != nullptr) {
      if (strict) {
        SweepPenetration<true, true>(S, H, pc, &gaps);
      } else {
        SweepPenetration<false, true>(S, H, pc, &gaps);
      }
      pc.SawGaps(gaps);
    } else if (strict) {
      SweepPenetration<true>(S, H, pc);
    } else {
      SweepPenetration<false>(S, H, pc);
    }
  };
  for (int j = 0; j < N; ++j) {
    if (refining) {
      pc.section_index = j;
      pc.gap_row = data->gap.data() + static_cast<size_t>(j) * M;
      pc.gap_lo = data->gap_lo.data() + j;
      pc.gap_hi = data->gap_hi.data() + j;
      *pc.gap_lo = 1;  // none written unless the sweep runs
      *pc.gap_hi = 0;
    }
    bool strict = false;
    int ns;
    Vector3 b;
    if (in_blocks) {
      const FrameBlock& f = blocks[FrameBlock::Block(j)];
      const int l = FrameBlock::Lane(j);
      ns = KernelScrewProfile<kAvx2>(screw_c, f, l, 0.0, hole.length, sr, sz, sk, slope,
                                     &strict);
      b = Vector3(f.b_x[l], f.b_y[l], f.b_z[l]);
    } else {
      ns = KernelScrewProfile<kAvx2>(screw_c, frames[j], 0.0, hole.length, sr, sz, sk, slope,
                                     &strict);
      b = frames[j].b;
    }
    run_section(ns, strict, b, model.hole_phase(j), stored_holes ? j : -1);
  }
  double volume = 0.0;
  if (!refining) {
    flush(&pc);
    volume = pc.volume;
  } else {
    // the weights of the base elements, then their forces in batches
    unsigned char* flag = data->flag.data();
    int* lo = data->flag_lo.data();
    int* hi = data->flag_hi.data();
    const double w_plain = 0.5 * dphi, w_fine = 0.5 * dphi / K;
    const int nb = pc.n;
    double* mr = data->base_mr.data();
    const internal::ElementArrays base{data->base_qx.data(), data->base_qy.data(),
                                       data->base_qz.data(), data->base_area.data(),
                                       data->base_slope.data(), mr, nb};
    // the compliance's shifts from the base elements with the plain weights (the refinement
    // moves little load), before the weights overwrite mr
    if (comp) internal::SolveCompliance(model, cf, base, set.stiffness * dphi, data);
    // the flanks in contact: those of the elements (each a strip's, so SawGaps has put
    // it in [used_lo, used_hi])
    uint64_t* contact = data->contact.data();
    int* count = data->contact_count.data();
    const int W = data->contact_words;
    for (int i = 0; i < nb; ++i) {
      const int m = data->base_label[i];
      if (!(m >= 0 && m < M)) continue;
      const int j = data->base_section[i];
      uint64_t& c = contact[static_cast<size_t>(m) * W + (j >> 6)];
      const uint64_t bit = uint64_t{1} << (j & 63);
      count[m] += (c & bit) == 0;
      c |= bit;
    }
    // Only flanks in contact in fewer than N sections can be flagged (a flagged run stops
    // where neither the flank nor its neighbours touch): when those carry less than
    // kRefineShare of the load, the refinement would be dropped below anyway (a thread
    // loaded all round), and the flags need not be worked out.
    double total = 0.0, partial = 0.0;
    for (int i = 0; i < nb; ++i) {
      const int m = data->base_label[i];
      total += mr[i];
      if (!(m >= 0 && m < M && count[m] >= N)) partial += mr[i];
    }
    auto refined_side = [&](int i, bool* l, bool* r) {
      const int j = data->base_section[i], m = data->base_label[i];
      const int left = j == 0 ? N - 1 : j - 1, ml = j == 0 ? m - 2 : m;
      const bool in = m >= 0 && m < M;
      *l = in && ml >= 0 && flag[static_cast<size_t>(left) * M + ml];
      *r = in && flag[static_cast<size_t>(j) * M + m];
    };
    bool refine_any = !(partial < kRefineShare * total);
    std::fill(data->flag.begin(), data->flag.end(), 0);
    std::fill(lo, lo + N, M);
    std::fill(hi, hi + N, -1);
    if (refine_any) {
      RefineFlags rf{N, M, pc.used_lo, pc.used_hi, data->gap.data(), data->gap_lo.data(),
                     data->gap_hi.data(), data->contact.data(),
                     W, data->contact_count.data(), flag, lo, hi};
      rf.Runs();
      // worth it only where the flagged flanks carry a good part of the load (none flagged:
      // only where there is no load at all, for the gaps' flags below)
      const bool any = rf.any;
      double flagged = 0.0;
      if (any) {
        for (int i = 0; i < nb; ++i) {
          bool l, r;
          refined_side(i, &l, &r);
          if (l || r) flagged += mr[i];
        }
      }
      refine_any = !(flagged < kRefineShare * total);
      if (refine_any) rf.Gaps();
      // (else the flags go unread)
    }
    if (refine_any) {
      for (int i = 0; i < nb; ++i) {
        bool l, r;
        refined_side(i, &l, &r);
        const double w = (l ? w_fine : w_plain) + (r ? w_fine : w_plain);
        volume += mr[i] * w;
        mr[i] *= set.stiffness * w;  // now k * volume
      }
    } else {  // every element weighs w_plain + w_plain = dphi
      const double w = w_plain + w_plain, kw = set.stiffness * w;
      for (int i = 0; i < nb; ++i) {
        volume += mr[i] * w;
        mr[i] *= kw;
      }
    }
    if (comp || record) internal::ApplyCompliance(model, cf, base, comp, data, out);
    for (int b = 0; b < nb; b += data->piece_capacity) {
      const int n = std::min(data->piece_capacity, nb - b);
      AddForces<kAvx2>(PieceBatch{data->base_qx.data() + b, data->base_qy.data() + b,
                                data->base_qz.data() + b, data->base_area.data() + b,
                                data->base_slope.data() + b, mr + b, n},
                     fp, &sums);
    }
    // the refined intervals' sub-sections, for their flagged flanks only
    pc.mode = PieceCollector::kSub;
    pc.gap_row = nullptr;
    pc.n = 0;
    pc.volume = 0.0;
    pc.weight = dphi / K;
    use_batch(&pc);
    for (int j = 0; j < N && refine_any; ++j) {
      const unsigned char* row = flag + static_cast<size_t>(j) * M;
      if (hi[j] < lo[j]) continue;
      ++out->refined_intervals;
      pc.keep_row = row;
      for (int i = 1; i < K; ++i) {
        const double phi = dphi * j + i * (dphi / K);
        const double lam = HolePhase(hole, phi);
        // the flagged flanks' z-range, padded by 1.5 pitches (a region spans less)
        const double z_lo = lam + (lo[j] - kLabelOffset - 3) * pc.half;
        const double z_hi = lam + (hi[j] - kLabelOffset + 4) * pc.half;
        const SectionFrame f = MakeSectionFrame(pose, std::cos(phi), std::sin(phi));
        bool strict = false;
        const int ns =
            KernelScrewProfile<kAvx2>(screw_c, f, std::max(0.0, z_lo),
                                      std::min(hole.length, z_hi), sr, sz, sk, slope, &strict);
        run_section(ns, strict, f.b, lam, -1);
      }
    }
    flush(&pc);
    volume += pc.volume;
  }
  out->F_s_h.head<3>() = R * sums.force;
  out->F_s_h.tail<3>() = R * sums.torque;
  out->normal_force_h = R * sums.normal;
  out->friction_force_h = R * sums.friction;
  out->normal_sum = sums.normal_sum;
  out->friction_sum = sums.friction_sum;
  out->overlap_volume = volume;
  out->contact_radius = sums.normal_sum > 0.0 ? sums.radius_moment / sums.normal_sum : 0.0;
  out->pieces = sums.pieces;
}

void WrenchBaseline(const ThreadModel& model, const Isometry3& X_hs, const Vector6& V_hs,
                    ThreadData* data, ThreadWrench* out) {
  WrenchKernel<false>(model, X_hs, V_hs, data, out);
}

#if SCREWSIM_AVX2_KERNEL
SCREWSIM_TARGET_AVX2 void WrenchAvx2(const ThreadModel& model, const Isometry3& X_hs,
                                 const Vector6& V_hs, ThreadData* data, ThreadWrench* out) {
  WrenchKernel<true>(model, X_hs, V_hs, data, out);
}

bool CpuHasAvx2Fma() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}
#else
bool CpuHasAvx2Fma() { return false; }
#endif

// The kernel a name selects: 0 baseline, 1 avx2-fma ("auto": the fastest this CPU runs);
// std::invalid_argument for an unknown name or a kernel this CPU lacks.
int KernelIndex(const std::string& name) {
  if (name == "auto") return CpuHasAvx2Fma() ? 1 : 0;
  if (name == "baseline") return 0;
  if (name == "avx2-fma") {
    if (!CpuHasAvx2Fma()) {
      throw std::invalid_argument(
          "kernel 'avx2-fma' needs a CPU with AVX2 and FMA (and a build for it); this one "
          "runs only 'baseline'");
    }
    return 1;
  }
  throw std::invalid_argument("kernel must be 'auto', 'baseline' or 'avx2-fma', got '" + name +
                              "'");
}

// The kernel in use. Starts as the environment variable SCREWSIM_THREAD_KERNEL says, or as
// the baseline when it is unset or names no kernel this CPU runs (the Python package rejects
// such a value at import; SetThreadKernel rejects it here). The baseline gives the same
// results on every x86-64 CPU.
std::atomic<int>& KernelChoice() {
  static std::atomic<int> choice([] {
    const char* env = std::getenv("SCREWSIM_THREAD_KERNEL");
    if (env == nullptr) return 0;
    try {
      return KernelIndex(env);
    } catch (const std::invalid_argument&) {
      return 0;
    }
  }());
  return choice;
}

}  // namespace

std::vector<std::string> ThreadKernels() {
  std::vector<std::string> out{"baseline"};
  if (CpuHasAvx2Fma()) out.push_back("avx2-fma");
  return out;
}

std::string ThreadKernel() {
  return KernelChoice().load(std::memory_order_relaxed) ? "avx2-fma" : "baseline";
}

void SetThreadKernel(const std::string& name) {
  KernelChoice().store(KernelIndex(name), std::memory_order_relaxed);
}

int ThreadFrameLanes() { return FrameLanesChoice().load(); }

void SetThreadFrameLanes(int lanes) {
  if (lanes != 2 && lanes != 4) {
    throw std::invalid_argument("lanes must be 2 or 4, got " + std::to_string(lanes));
  }
  if (lanes == 4 && !CpuHasAvx()) {
    throw std::invalid_argument("lanes 4 need a CPU with AVX (and a build for it)");
  }
  FrameLanesChoice().store(lanes);
}

namespace internal {

void CalcThreadWrenchInDomain(const ThreadModel& model, const Isometry3& X_hs,
                              const Vector6& V_hs, ThreadData* data, ThreadWrench* out) {
#if SCREWSIM_AVX2_KERNEL
  if (KernelChoice().load(std::memory_order_relaxed)) {
    WrenchAvx2(model, X_hs, V_hs, data, out);
    return;
  }
#endif
  WrenchBaseline(model, X_hs, V_hs, data, out);
}

void CalcThreadSectionInDomain(const ThreadModel& model, double phi, const Isometry3& X_hs,
                               ThreadSection* out) {
  const ThreadGeometry& screw = model.screw();
  const ThreadGeometry& hole = model.hole();
  *out = ThreadSection{};
  out->phi = phi;
  double phi_w = std::fmod(phi, kTwoPi);
  if (phi_w < 0.0) phi_w += kTwoPi;
  const SectionFrame frame = MakeSectionFrame(screw, X_hs, std::cos(phi), std::sin(phi));
  const int ns_max = MaxProfileVertices(screw), nh_max = MaxProfileVertices(hole);
  std::vector<double> sr(ns_max), sz(ns_max), sk(ns_max), slope(ns_max), hr(nh_max), hz(nh_max),
      hk(nh_max);
  const double inf = std::numeric_limits<double>::infinity();
  const int ns =
      ScrewProfile(screw, frame, -inf, inf, sr.data(), sz.data(), sk.data(), slope.data());
  const int nh =
      HoleProfile(hole, HolePhase(hole, phi_w), -inf, inf, hr.data(), hz.data(), hk.data());
  out->screw_rho.assign(sr.begin(), sr.begin() + ns);
  out->screw_z.assign(sz.begin(), sz.begin() + ns);
  out->hole_rho.assign(hr.begin(), hr.begin() + nh);
  out->hole_z.assign(hz.begin(), hz.begin() + nh);
  out->region_start.push_back(0);
  RegionRecorder rec{out, {}, {}, {}, {}};
  SweepPenetration(Polyline{sr.data(), sz.data(), sk.data(), ns},
                   Polyline{hr.data(), hz.data(), hk.data(), nh}, rec);
}

}  // namespace internal

}  // namespace screwsim::thread
