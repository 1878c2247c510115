#include "screwsim/thread/model.hpp"

#include <algorithm>
#include <cmath>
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

// Turns each penetration region into one force element (paper III-A): its centroid q in {s}
// coordinates (stored as area (q - o), o = -R^T p_HoSo being the same for every section), its
// area, k * volume, and the flank slope of the screw segment under the centroid. The elements
// of many sections are batched, then evaluated by AddPieceForces.
struct PieceCollector {
  const SectionFrame* frame = nullptr;
  const double* slope = nullptr;  // screw flank slope per segment
  const double* seg_z = nullptr;  // screw vertex z (the segments' ends)
  double k_dphi = 0.0;
  // per element: area (q - o) (in {s}), area, k * volume, flank slope
  double *qx = nullptr, *qy = nullptr, *qz = nullptr, *areas = nullptr, *normal = nullptr,
         *g = nullptr;
  double* s[12] = {};  // scratch arrays for AddPieceForces
  int n = 0;
  double volume = 0.0;  // sum of mr (times dphi later)
  // the region being accumulated
  int first_seg = -1, last_seg = -1;
  double area = 0.0, mz = 0.0, mr = 0.0;

  void Strip(int i, double za, double zb, double rsa, double rsb, double rha, double rhb) {
    if (first_seg < 0) first_seg = i;
    last_seg = i;
    StripMoments(za, zb, rsa, rsb, rha, rhb, &area, &mz, &mr);
  }

  void EndRegion() {
    if (area > kMinPieceArea && mr > 0.0) {
      // the segment under the centroid: z_c = mz / area <= seg_z[seg + 1]
      int seg = first_seg;
      while (seg < last_seg && seg_z[seg + 1] * area < mz) ++seg;
      // area * (q - o) = mr b + mz c; the division waits for the vectorized pass
      const Vector3 aq = mr * frame->b + mz * frame->c;
      qx[n] = aq.x();
      qy[n] = aq.y();
      qz[n] = aq.z();
      areas[n] = area;
      normal[n] = k_dphi * mr;  // k * volume
      g[n] = slope[seg];
      volume += mr;
      ++n;
    }
    first_seg = -1;
    area = mz = mr = 0.0;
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
  bool moving;  // the twist is non-zero (else there is neither friction nor damping)
  Vector3 v_s, w_s, o;  // twist of {s} and o = -R^T p_HoSo, in {s} coordinates
};

// Forces of the batched pieces [0, n) (model.hpp) as array expressions over the collector's
// buffers: Eigen evaluates them in SIMD packets, so the square roots and divisions of several
// pieces proceed at once. Everything in {s} coordinates.
void AddPieceForces(const PieceCollector& c, const ForceParams& fp, ForceSums* sums) {
  using Eigen::ArrayXd;
  using Map = Eigen::Map<ArrayXd>;
  const int n = c.n;
  if (n == 0) return;
  const double kappa = fp.kappa;
  const Map g(c.g, n);
  Map N(c.normal, n);
  Map r(c.s[0], n), inv(c.s[1], n), nx(c.s[2], n), ny(c.s[3], n), nz(c.s[4], n);
  Map x(c.s[9], n), y(c.s[10], n), z(c.s[11], n);
  inv = Map(c.areas, n).inverse();
  x = Map(c.qx, n) * inv + fp.o.x();
  y = Map(c.qy, n) * inv + fp.o.y();
  z = Map(c.qz, n) * inv + fp.o.z();
  // n ~ e_r + g (kappa / r) e_theta - g e_u; times r^2:
  //   n ~ (r x - g kappa y, r y + g kappa x, -g r^2),  |.|^2 = r^2 (r^2 (1 + g^2) + g^2 kappa^2)
  r = (x.square() + y.square()).max(1e-300).sqrt();
  inv = (r.square() * (r.square() * (1.0 + g.square()) + (kappa * g).square())).rsqrt();
  nx = (r * x - kappa * g * y) * inv;
  ny = (r * y + kappa * g * x) * inv;
  nz = -g * r.square() * inv;
  Map tx(c.s[5], n), ty(c.s[6], n), tz(c.s[7], n), vn(c.s[8], n);
  if (fp.moving) {
    // velocity of the screw at q relative to the hole, and its normal part (> 0: into the wall)
    tx = fp.v_s.x() + fp.w_s.y() * z - fp.w_s.z() * y;
    ty = fp.v_s.y() + fp.w_s.z() * x - fp.w_s.x() * z;
    tz = fp.v_s.z() + fp.w_s.x() * y - fp.w_s.y() * x;
    vn = tx * nx + ty * ny + tz * nz;
    // Hunt-Crossley damping: N = k V (1 + d v_n), never pulling
    if (fp.damping > 0.0) N = (N * (1.0 + fp.damping * vn)).max(0.0);
  }
  // normal forces -N n and their moments q x f
  Vector3 normal(-(N * nx).sum(), -(N * ny).sum(), -(N * nz).sum());
  Vector3 torque(-(N * (y * nz - z * ny)).sum(), -(N * (z * nx - x * nz)).sum(),
                 -(N * (x * ny - y * nx)).sum());
  sums->radius_moment += (N * r).sum();
  Vector3 friction = Vector3::Zero();
  if (fp.moving && fp.mu > 0.0) {
    // the tangential velocity v_t and f_t = -mu N v_t / sqrt(|v_t|^2 + v_slip^2)
    Map cf(c.s[1], n);
    tx -= vn * nx;
    ty -= vn * ny;
    tz -= vn * nz;
    vn = tx.square() + ty.square() + tz.square();  // |v_t|^2
    cf = fp.mu * N * (vn + fp.v_slip2).rsqrt();
    friction = Vector3(-(cf * tx).sum(), -(cf * ty).sum(), -(cf * tz).sum());
    torque -= Vector3((cf * (y * tz - z * ty)).sum(), (cf * (z * tx - x * tz)).sum(),
                      (cf * (x * ty - y * tx)).sum());
    sums->friction_sum += (cf * vn.sqrt()).sum();
  }
  sums->normal += normal;
  sums->friction += friction;
  sums->force += normal + friction;
  sums->torque += torque;
  sums->normal_sum += N.sum();
  sums->pieces += n;
}

// Records each region's polygon, area and centroid (for CalcThreadSection).
struct RegionRecorder {
  ThreadSection* out;
  std::vector<double> top_r, top_z, bot_r, bot_z;
  double area = 0.0, mz = 0.0, mr = 0.0;

  void Strip(int, double za, double zb, double rsa, double rsb, double rha, double rhb) {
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
    : screw_(screw), hole_(hole), settings_(settings) {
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
  cos_phi_.resize(settings.sections);
  sin_phi_.resize(settings.sections);
  for (int j = 0; j < settings.sections; ++j) {
    cos_phi_[j] = std::cos(section_angle(j));
    sin_phi_[j] = std::sin(section_angle(j));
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
  for (auto* v : {&piece_qx, &piece_qy, &piece_qz, &piece_area, &piece_normal, &piece_slope}) {
    v->resize(piece_capacity);
  }
  piece_scratch.resize(12 * piece_capacity);
}

void CalcThreadWrench(const ThreadModel& model, const Isometry3& X_hs, const Vector6& V_hs,
                      ThreadData* data, ThreadWrench* out) {
  const ThreadGeometry& screw = model.screw();
  const ThreadGeometry& hole = model.hole();
  const ThreadSettings& set = model.settings();
  const Matrix3& R = X_hs.linear();
  const int N = model.sections();
  const double dphi = kTwoPi / N;

  ForceParams fp;
  fp.kappa = screw.lead_per_radian();
  fp.mu = set.friction;
  fp.v_slip2 = set.slip_velocity * set.slip_velocity;
  fp.damping = set.damping;
  fp.v_s = R.transpose() * V_hs.head<3>();
  fp.w_s = R.transpose() * V_hs.tail<3>();
  fp.o = -(R.transpose() * X_hs.translation());
  fp.moving = (fp.mu > 0.0 || fp.damping > 0.0) &&
              (fp.v_s.squaredNorm() > 0.0 || fp.w_s.squaredNorm() > 0.0);

  PieceCollector pc;
  pc.slope = data->screw_slope.data();
  pc.seg_z = data->screw_z.data();
  pc.k_dphi = set.stiffness * dphi;
  pc.qx = data->piece_qx.data();
  pc.qy = data->piece_qy.data();
  pc.qz = data->piece_qz.data();
  pc.areas = data->piece_area.data();
  pc.normal = data->piece_normal.data();
  pc.g = data->piece_slope.data();
  for (int k = 0; k < 12; ++k) pc.s[k] = data->piece_scratch.data() + k * data->piece_capacity;
  ForceSums sums;

  double* sr = data->screw_rho.data();
  double* sz = data->screw_z.data();
  double* sk = data->screw_k.data();
  double* slope = data->screw_slope.data();
  double* hr = data->hole_rho.data();
  double* hz = data->hole_z.data();
  double* hk = data->hole_k.data();
  for (int j = 0; j < N; ++j) {
    const SectionFrame frame = MakeSectionFrame(screw, X_hs, model.cos_phi(j), model.sin_phi(j));
    const int ns = ScrewProfile(screw, frame, 0.0, hole.length, sr, sz, sk, slope);
    if (ns < 2) continue;
    const int nh = HoleProfile(hole, HolePhase(hole, model.section_angle(j)), sz[0], sz[ns - 1],
                               hr, hz, hk);
    if (nh < 2) continue;
    if (pc.n + ns + nh > data->piece_capacity) {  // a section adds fewer than ns + nh
      AddPieceForces(pc, fp, &sums);
      pc.n = 0;
    }
    pc.frame = &frame;
    SweepPenetration(Polyline{sr, sz, sk, ns}, Polyline{hr, hz, hk, nh}, pc);
  }
  AddPieceForces(pc, fp, &sums);
  out->F_s_h.head<3>() = R * sums.force;
  out->F_s_h.tail<3>() = R * sums.torque;
  out->normal_force_h = R * sums.normal;
  out->friction_force_h = R * sums.friction;
  out->normal_sum = sums.normal_sum;
  out->friction_sum = sums.friction_sum;
  out->overlap_volume = pc.volume * dphi;
  out->contact_radius = sums.normal_sum > 0.0 ? sums.radius_moment / sums.normal_sum : 0.0;
  out->pieces = sums.pieces;
}

void CalcThreadSection(const ThreadModel& model, double phi, const Isometry3& X_hs,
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

}  // namespace screwsim::thread
