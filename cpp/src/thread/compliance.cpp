// The series-spring load distribution over the engaged turns (compliance.hpp): the node
// system's assembly and solve, and the elements' scaling. Kept out of model.cpp so that the
// kernels' code (and GCC's inlining and FMA contraction there) stays as it was.
#include <algorithm>
#include <cmath>

#include "screwsim/thread/compliance.hpp"
#include "screwsim/thread/model.hpp"

namespace screwsim::thread::internal {

namespace {

// Element i's point: its depth z_h below the entry face, its axial force a on the screw along
// h_z (N; the normal force of model.hpp's AddPieceForces, projected), for the normal force
// N = weight * e.normal[i].
inline void ElementLoad(const ComplianceFrame& f, const ElementArrays& e, int i, double weight,
                        double* z_h, double* a) {
  const double inv = 1.0 / e.area[i];
  const double x = e.qx[i] * inv + f.o.x(), y = e.qy[i] * inv + f.o.y(),
               z = e.qz[i] * inv + f.o.z();
  *z_h = f.c.x() * x + f.c.y() * y + f.c.z() * z + f.p_z;
  const double r = std::max(std::sqrt(x * x + y * y), 1e-150), g = e.g[i];
  const double kg = f.kappa * g;
  // the force on the screw is -N m / |m_s| (model.cpp, PieceForces); its part along h_z = c
  const double mc = (r * x - kg * y) * f.c.x() + (r * y + kg * x) * f.c.y() - g * r * r * f.c.z();
  const double ms = r * std::sqrt(r * r * (1.0 + f.s2) + f.kappa2_s2);
  *a = -weight * e.normal[i] * mc / ms;
}

// u at depth z from the node shifts (node b at z = b h, u_0 = 0, n nodes past it)
inline double ShiftAt(const double* U, int n, double inv_h, double z) {
  const double t = std::clamp(z * inv_h, 0.0, static_cast<double>(n));
  const int b = std::min(static_cast<int>(t), n - 1);
  const double f = t - b;
  return (1.0 - f) * U[b] + f * U[b + 1];
}

}  // namespace

void SolveCompliance(const ThreadModel& model, const ComplianceFrame& f, const ElementArrays& e,
                     double weight, ThreadData* data) {
  const int n_max = data->compliance_nodes_max;
  const double h = model.compliance_node_spacing(), inv_h = 1.0 / h;
  const double S = 1.0 / (model.series_compliance() * h);  // N/m: one node's bar springs
  const double dr = model.strip_height();
  double* A = data->node_load.data();
  double* Kd = data->node_diag.data();
  double* Ko = data->node_off.data();
  double* U = data->node_u.data();
  double* cp = data->node_scratch.data();
  unsigned char* drop = data->compliance_drop.data();
  data->compliance_nodes = 0;
  if (e.n == 0) return;
  // the nodes that reach the deepest element
  double z_max = 0.0;
  for (int i = 0; i < e.n; ++i) {
    double z, a;
    ElementLoad(f, e, i, weight, &z, &a);
    z_max = std::max(z_max, z);
    drop[i] = 0;
  }
  const int n = std::clamp(static_cast<int>(std::ceil(z_max * inv_h)), 1, n_max);
  for (int sweep = 0; sweep < kComplianceSweeps; ++sweep) {
    std::fill(A, A + n + 2, 0.0);
    std::fill(Kd, Kd + n + 2, 0.0);
    std::fill(Ko, Ko + n + 2, 0.0);
    for (int i = 0; i < e.n; ++i) {
      if (drop[i]) continue;
      double z, a;
      ElementLoad(f, e, i, weight, &z, &a);
      const double kap = std::abs(a) * dr / e.area[i];  // kappa_P (N/m)
      const double t = std::clamp(z * inv_h, 0.0, static_cast<double>(n));
      const int b = std::min(static_cast<int>(t), n - 1);
      const double w1 = t - b, w0 = 1.0 - w1;
      A[b] += w0 * a;
      A[b + 1] += w1 * a;
      Kd[b] += kap * w0 * w0;
      Kd[b + 1] += kap * w1 * w1;
      Ko[b] += kap * w0 * w1;
    }
    // rows b = 1..n: (S (1 + [b < n]) + Kd_b) U_b + (Ko_{b-1} - S) U_{b-1} + (Ko_b - S) U_{b+1}
    // = A_b (node 0, the entry face, is held: U_0 = 0); Thomas' algorithm (the matrix is
    // symmetric and diagonally dominant: a stiffness matrix)
    U[0] = 0.0;
    double prev_c = 0.0, prev_d = 0.0;
    for (int b = 1; b <= n; ++b) {
      const double lower = b > 1 ? Ko[b - 1] - S : 0.0;
      const double diag = S * (b < n ? 2.0 : 1.0) + Kd[b];
      const double upper = b < n ? Ko[b] - S : 0.0;
      const double m = diag - lower * prev_c;
      prev_c = upper / m;
      prev_d = (A[b] - lower * prev_d) / m;
      cp[b] = prev_c;
      U[b] = prev_d;
    }
    for (int b = n - 1; b >= 1; --b) U[b] -= cp[b] * U[b + 1];
    // the elements that this shift separates leave the system
    bool dropped = false;
    for (int i = 0; i < e.n; ++i) {
      if (drop[i]) continue;
      double z, a;
      ElementLoad(f, e, i, weight, &z, &a);
      const double s = 1.0 - (a > 0.0 ? 1.0 : a < 0.0 ? -1.0 : 0.0) * dr *
                                 ShiftAt(U, n, inv_h, z) / e.area[i];
      if (s < 0.0) drop[i] = 1, dropped = true;
    }
    if (!dropped) break;
  }
  data->compliance_nodes = n;
}

void ApplyCompliance(const ThreadModel& model, const ComplianceFrame& f, const ElementArrays& e,
                     bool scale, ThreadData* data, ThreadWrench* out) {
  const int n = data->compliance_nodes;
  scale = scale && n > 0;
  const double inv_h = 1.0 / model.compliance_node_spacing(), dr = model.strip_height();
  const double* U = data->node_u.data();
  const double inv_p = 1.0 / model.hole().pitch;
  const int turns = static_cast<int>(data->turn_load.size());
  for (int i = 0; i < e.n; ++i) {
    double z, a;
    ElementLoad(f, e, i, 1.0, &z, &a);
    double s = 1.0;
    if (scale) {
      const double u = ShiftAt(U, n, inv_h, z);
      s = std::max(0.0, 1.0 - (a > 0.0 ? 1.0 : a < 0.0 ? -1.0 : 0.0) * dr * u / e.area[i]);
      e.normal[i] *= s;
      out->elastic_shift = std::max(out->elastic_shift, std::abs(u));
    }
    if (data->record_turns && turns > 0) {
      const int t = std::clamp(static_cast<int>(std::floor(z * inv_p)), 0, turns - 1);
      data->turn_load[t] += s * a;
    }
  }
}

}  // namespace screwsim::thread::internal
