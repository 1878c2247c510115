#include "screwsim/thread/model.hpp"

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

// Merges the strips of a region that lie under one screw flank into a piece, and turns each
// piece into its normal and friction force (model.hpp).
struct PieceForces {
  // section inputs
  const SectionFrame* frame;
  const double* slope;
  double kappa, k_dphi, mu, v_slip2;
  Vector3 v_s, w_s;  // twist of {s} in {s} coordinates
  // the piece being accumulated
  int seg = -1;
  double area = 0.0, mz = 0.0, mr = 0.0;
  // totals, in {s} coordinates
  Vector3 force = Vector3::Zero(), torque = Vector3::Zero();
  Vector3 normal = Vector3::Zero(), friction = Vector3::Zero();
  double normal_sum = 0.0, friction_sum = 0.0, volume = 0.0, radius_moment = 0.0;
  int pieces = 0;

  void Strip(int i, double za, double zb, double rsa, double rsb, double rha, double rhb) {
    if (i != seg) {
      Flush();
      seg = i;
    }
    StripMoments(za, zb, rsa, rsb, rha, rhb, &area, &mz, &mr);
  }
  void EndRegion() { Flush(); }

  void Flush() {
    if (area > 0.0 && mr > 0.0) AddPiece();
    seg = -1;
    area = mz = mr = 0.0;
  }

  void AddPiece() {
    const double rho_c = mr / area, z_c = mz / area;
    const Vector3 q = rho_c * frame->b + z_c * frame->c + frame->o;  // centroid, {s} coords
    const double r2 = q.x() * q.x() + q.y() * q.y();
    if (!(r2 > 0.0)) return;
    const double inv_r = 1.0 / std::sqrt(r2);
    const double g = slope[seg];
    const double gk = g * kappa * inv_r * inv_r;
    // n ~ e_r + g (kappa / r) e_theta - g e_u
    Vector3 n(q.x() * inv_r - gk * q.y(), q.y() * inv_r + gk * q.x(), -g);
    n *= 1.0 / std::sqrt(1.0 + g * g * (1.0 + kappa * kappa * inv_r * inv_r));
    const double N = k_dphi * mr;  // k * volume
    const Vector3 fn = -N * n;
    const Vector3 vel = v_s + w_s.cross(q);
    const Vector3 vt = vel - vel.dot(n) * n;
    const double vt2 = vt.squaredNorm();
    const Vector3 ft = (-mu * N / std::sqrt(vt2 + v_slip2)) * vt;
    const Vector3 f = fn + ft;
    force += f;
    torque += q.cross(f);
    normal += fn;
    friction += ft;
    normal_sum += N;
    friction_sum += mu * N * std::sqrt(vt2 / (vt2 + v_slip2));
    volume += mr;
    radius_moment += N / inv_r;
    ++pieces;
  }
};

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
  screw_slope.resize(ns);
  hole_rho.resize(nh);
  hole_z.resize(nh);
}

void CalcThreadWrench(const ThreadModel& model, const Isometry3& X_hs, const Vector6& V_hs,
                      ThreadData* data, ThreadWrench* out) {
  const ThreadGeometry& screw = model.screw();
  const ThreadGeometry& hole = model.hole();
  const ThreadSettings& set = model.settings();
  const Matrix3& R = X_hs.linear();
  const int N = model.sections();
  const double dphi = kTwoPi / N;

  PieceForces acc;
  acc.slope = data->screw_slope.data();
  acc.kappa = screw.lead_per_radian();
  acc.k_dphi = set.stiffness * dphi;
  acc.mu = set.friction;
  acc.v_slip2 = set.slip_velocity * set.slip_velocity;
  acc.v_s = R.transpose() * V_hs.head<3>();
  acc.w_s = R.transpose() * V_hs.tail<3>();

  double* sr = data->screw_rho.data();
  double* sz = data->screw_z.data();
  double* hr = data->hole_rho.data();
  double* hz = data->hole_z.data();
  double* slope = data->screw_slope.data();
  for (int j = 0; j < N; ++j) {
    const SectionFrame frame = MakeSectionFrame(screw, X_hs, model.cos_phi(j), model.sin_phi(j));
    const int ns = ScrewProfile(screw, frame, 0.0, hole.length, sr, sz, slope);
    if (ns < 2) continue;
    const int nh = HoleProfile(hole, HolePhase(hole, model.section_angle(j)), sz[0], sz[ns - 1],
                               hr, hz);
    if (nh < 2) continue;
    acc.frame = &frame;
    SweepPenetration(sr, sz, ns, hr, hz, nh, acc);
  }
  out->F_s_h.head<3>() = R * acc.force;
  out->F_s_h.tail<3>() = R * acc.torque;
  out->normal_force_h = R * acc.normal;
  out->friction_force_h = R * acc.friction;
  out->normal_sum = acc.normal_sum;
  out->friction_sum = acc.friction_sum;
  out->overlap_volume = acc.volume * dphi;
  out->contact_radius = acc.normal_sum > 0.0 ? acc.radius_moment / acc.normal_sum : 0.0;
  out->pieces = acc.pieces;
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
  std::vector<double> sr(ns_max), sz(ns_max), slope(ns_max), hr(nh_max), hz(nh_max);
  const double inf = std::numeric_limits<double>::infinity();
  const int ns = ScrewProfile(screw, frame, -inf, inf, sr.data(), sz.data(), slope.data());
  const int nh = HoleProfile(hole, HolePhase(hole, phi_w), -inf, inf, hr.data(), hz.data());
  out->screw_rho.assign(sr.begin(), sr.begin() + ns);
  out->screw_z.assign(sz.begin(), sz.begin() + ns);
  out->hole_rho.assign(hr.begin(), hr.begin() + nh);
  out->hole_z.assign(hz.begin(), hz.begin() + nh);
  out->region_start.push_back(0);
  RegionRecorder rec{out, {}, {}, {}, {}};
  SweepPenetration(sr.data(), sz.data(), ns, hr.data(), hz.data(), nh, rec);
}

}  // namespace screwsim::thread
