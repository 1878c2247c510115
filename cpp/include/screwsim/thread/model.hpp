// The thread-interaction model: the wrench of a tapped hole on a screw (paper III-A).
//
// Inputs:  X_hs  pose of the screw frame {s} in the hole frame {h} (see geometry.hpp);
//          V_hs  twist [v; w] of {s} relative to {h}, expressed in {h}: v is the velocity of
//                the origin of {s}, w the angular velocity.
// Output:  F_s_h = [f; tau], the wrench of the hole on the screw, expressed in {h}, torque
//          about the origin of {s} (the screw's tip point on its axis).
//
// Model. N sections phi_j = 2 pi j / N, dphi = 2 pi / N (section.hpp). Each penetration
// region P of a section (area A_P, centroid (rho_P, z_P) in P_phi) is one force element, as in
// the paper: it stands for the ring sector swept by dphi, of volume V_P = A_P rho_P dphi
// (Pappus), and carries
//   normal force     N_P = k V_P,   k in N/m^3 (= N per m^2 of section area per m of arc),
//                    on the screw along -n_P, n_P the unit outward normal of the screw's
//                    helical flank under the centroid (the flank of the screw segment whose
//                    z-range holds z_P), at the centroid's 3-D point q = rho_P e_rho + z_P h_z:
//                    in {s}-cylindrical coordinates (r, theta, u) of q,
//                        n ~ e_r + g (kappa / r) e_theta - g e_u,   g = dr/du = +-s,
//                    the gradient of r - f(u - kappa theta). Its e_theta ("lead") component
//                    makes n orthogonal to the screw motion (w = s_z, v = kappa s_z), so with
//                    mu = 0 the wrench is reciprocal to it: tau_z + kappa f_z = 0 about {s}'s
//                    axis, exactly.
//   damping          optional (Hunt-Crossley): N_P = max(0, k V_P (1 + d v_n)), v_n = v_q . n_P
//                    the normal part of the screw's velocity at q relative to the hole,
//                    v_q = v + w x (q - p_HoSo) (> 0: into the wall); d in s/m, default 0.
//                    It vanishes with the penetration, so the force stays continuous.
//   friction force   -mu N_P v_t / sqrt(|v_t|^2 + v_slip^2), v_t the tangential part (to n_P)
//                    of v_q. Coulomb's law, regularized below the slip velocity v_slip (there
//                    it is viscous with coefficient mu N_P / v_slip).
//
// All forces are summed with their moments about the origin of {s}. Cost: O(N x engaged
// turns); no allocation after the ThreadData is made.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "screwsim/notation.hpp"
#include "screwsim/thread/compliance.hpp"
#include "screwsim/thread/geometry.hpp"
#include "screwsim/thread/section.hpp"

namespace screwsim::thread {

// Defaults, chosen and measured in docs/THREAD_MODEL.md.
inline constexpr double kDefaultStiffness = 1.0e10;     // k (N/m^3), see docs/THREAD_MODEL.md
inline constexpr double kDefaultFriction = 0.15;        // mu: lubricated steel on steel
inline constexpr double kDefaultSlipVelocity = 1.0e-4;  // v_slip (m/s)
inline constexpr int kDefaultSections = 10;             // N (docs/THREAD_MODEL.md)
inline constexpr int kDefaultRefine = 8;                // K: steps per refined interval
inline constexpr double kDefaultHoleScale = 1.07;       // hole radii / screw radii (paper)

struct ThreadSettings {
  double stiffness = kDefaultStiffness;        // k (N/m^3), > 0
  double friction = kDefaultFriction;          // mu, in [0, 10]
  double slip_velocity = kDefaultSlipVelocity; // v_slip (m/s), > 0
  double damping = 0.0;                        // d (s/m), >= 0: Hunt-Crossley normal damping
  int sections = kDefaultSections;             // N, in [1, 100000]
  // K, in [1, 64]: where a flank's contact starts or ends between sections (or may touch
  // between them), its whole contact run is integrated with K times finer steps (docs/
  // THREAD_MODEL.md, "Integration over phi"); 1: the plain trapezoidal rule on N sections.
  int refine = kDefaultRefine;
  // The load distribution over the engaged turns (compliance.hpp): the axial compliance of the
  // screw's core and of the tapped part in series with the flank contacts. Off: rigid, every
  // turn loaded alike (the paper's model, and the NumPy reference's).
  bool compliance = false;
  double elastic_modulus = kSteelModulus;  // E of screw and tapped part (Pa), > 0
  double part_outer_radius = 0.0;  // R_o (m), > hole major radius; 0: kPartOuterScale * c1
};

// The constant, validated model: geometry, settings and the section angles.
class ThreadModel {
 public:
  // Throws std::invalid_argument naming the bad parameter ("screw.pitch", "hole.minor_radius",
  // "stiffness", ...). The hole must have the screw's pitch and admit it concentrically:
  // hole minor radius in (screw minor, screw major), hole major radius > screw major.
  ThreadModel(const ThreadGeometry& screw, const ThreadGeometry& hole,
              const ThreadSettings& settings = {});

  const ThreadGeometry& screw() const { return screw_; }
  const ThreadGeometry& hole() const { return hole_; }  // hole().length is the hole's depth
  const ThreadSettings& settings() const { return settings_; }
  int sections() const { return settings_.sections; }
  int refine() const { return settings_.refine; }
  double section_angle(int j) const { return kTwoPi * j / settings_.sections; }
  double cos_phi(int j) const { return cos_phi_[j]; }
  double sin_phi(int j) const { return sin_phi_[j]; }
  // [sections() + kFrameLanes - 1]: the last section's angle repeated (FillSectionFrames' lanes)
  const double* cos_phis() const { return cos_phi_.data(); }
  const double* sin_phis() const { return sin_phi_.data(); }
  // the hole's lead phase kappa phi_j of base section j, in [0, p)
  double hole_phase(int j) const { return hole_phase_[j]; }
  const ProfileConsts& screw_consts() const { return screw_consts_; }
  const ProfileConsts& hole_consts() const { return hole_consts_; }

  // Half-width of the axial free play of a concentric, phase-aligned screw (m): the contact
  // starts where the flank gap is smallest, at the hole's minor or the screw's major radius.
  double axial_free_play() const;

  // The largest distance (m) of the screw axis from the hole axis where the screw is in the
  // hole, in the model's domain (CheckThreadPose): hole major radius - screw minor radius.
  double max_radial_offset() const { return hole_.major_radius - screw_.minor_radius; }

  // The hole's section profile at base section j over the whole depth (HoleProfile; it does
  // not depend on the screw's pose, so it is written once here): vertices [0, n) of rho, z
  // and the segment slopes k, first label *first. False when the profiles were not stored
  // (more than kMaxStoredHoleVertices in all): then the caller writes them itself.
  bool hole_section(int j, const double** rho, const double** z, const double** k, int* n,
                    long* first) const {
    if (hole_count_.empty()) return false;
    const size_t o = static_cast<size_t>(j) * hole_stride_;
    *rho = hole_rho_.data() + o;
    *z = hole_z_.data() + o;
    *k = hole_k_.data() + o;
    *n = hole_count_[j];
    *first = hole_first_[j];
    return true;
  }
  bool stores_hole_sections() const { return !hole_count_.empty(); }

  // The series-spring compliance (compliance.hpp), whether or not settings().compliance:
  double shank_area() const { return shank_area_; }  // A_s (m^2)
  double part_area() const { return part_area_; }    // A_n (m^2)
  double part_outer_radius() const { return part_outer_radius_; }  // R_o (m)
  // 1 / (E A_s) + 1 / (E A_n) (1/N): the relative axial stretch per unit length and force
  double series_compliance() const { return series_compliance_; }
  double strip_height() const { return screw_.major_radius - hole_.minor_radius; }  // Dr (m)
  double compliance_node_spacing() const { return hole_.pitch / kComplianceNodesPerPitch; }
  static constexpr size_t kMaxStoredHoleVertices = size_t{1} << 20;  // 24 MiB

 private:
  ThreadGeometry screw_, hole_;
  ThreadSettings settings_;
  ProfileConsts screw_consts_, hole_consts_;
  std::vector<double> cos_phi_, sin_phi_, hole_phase_;
  int hole_stride_ = 0;
  std::vector<double> hole_rho_, hole_z_, hole_k_;
  std::vector<int> hole_count_;
  std::vector<long> hole_first_;
  double shank_area_ = 0.0, part_area_ = 0.0, part_outer_radius_ = 0.0,
         series_compliance_ = 0.0;
};

// The mutable workspace for one caller (one per thread): profile buffers sized at
// construction, so CalcThreadWrench never allocates.
struct ThreadData {
  explicit ThreadData(const ThreadModel& model);
  // the base sections' frames: in blocks, or (a screw axis normal to some section's plane)
  // one by one
  std::vector<FrameBlock> frame_blocks;
  std::vector<SectionFrame> frames;
  // section profiles: vertices, segment slopes drho/dz, screw flank slopes dr/du
  std::vector<double> screw_rho, screw_z, screw_k, screw_slope, hole_rho, hole_z, hole_k;
  // a batch of force elements (regions): area x centroid offset in {s}, area, k * volume,
  // flank slope
  std::vector<double> piece_qx, piece_qy, piece_qz, piece_area, piece_normal, piece_slope;
  int piece_capacity = 0;
  // refinement (refine > 1): the base sections' elements all wait for their weights
  std::vector<double> base_qx, base_qy, base_qz, base_area, base_mr, base_slope;
  std::vector<int> base_label, base_section;
  int base_capacity = 0;
  // per base section j and hole flank label m (index j * labels + m + kLabelOffset): the
  // largest penetration d (written for the labels [gap_lo[j], gap_hi[j]] that section j's
  // sweep met; the flank is not in the section elsewhere), refinement
  int labels = 0;
  std::vector<double> gap;
  std::vector<int> gap_lo, gap_hi;
  std::vector<unsigned char> flag;
  // per label m, contact_words words: bit j (word j / 64) set where the flank touches in
  // base section j
  int contact_words = 0;
  std::vector<uint64_t> contact;
  std::vector<int> flag_lo, flag_hi;  // per interval: the flagged labels' index range
  std::vector<int> contact_count;     // per label: the base sections with contact
  // compliance (compliance.hpp; when on, the base_* arrays hold every element even without
  // refinement): the node system, nodes [0, compliance_nodes] of this wrench (0: not solved)
  int compliance_nodes_max = 0, compliance_nodes = 0;
  std::vector<double> node_load, node_diag, node_off, node_u, node_scratch;
  std::vector<unsigned char> compliance_drop;  // per element: left the system (no contact)
  // With record_turns, the wrench writes turn_load[t]: the axial force (N, along h_z, normal
  // forces only) of the flanks at depth [t p, (t + 1) p) below the entry face, one per turn
  // of the hole (the NumPy reference's and the tests' view; not for the physics loop).
  bool record_turns = false;
  std::vector<double> turn_load;
};

// The wrench and its by-products.
struct ThreadWrench {
  Vector6 F_s_h = Vector6::Zero();        // [f; tau] on the screw, in {h}, about So (N, N m)
  Vector3 normal_force_h = Vector3::Zero();    // sum of the normal forces, in {h} (N)
  Vector3 friction_force_h = Vector3::Zero();  // sum of the friction forces, in {h} (N)
  double normal_sum = 0.0;     // sum of |normal forces| (N)
  double friction_sum = 0.0;   // sum of |friction forces| (N)
  double overlap_volume = 0.0; // sum of V_P (m^3)
  double contact_radius = 0.0; // normal-force-weighted mean distance of the pieces from the
                               // screw axis (m), 0 without contact
  int pieces = 0;              // force elements
  int refined_intervals = 0;   // intervals between sections integrated with refine steps
  double elastic_shift = 0.0;  // compliance: the largest |u| of a loaded element (m), else 0
};

// The model's domain (docs/THREAD_MODEL.md, "Domain"): a screw in its hole. With theta the
// tilt (the angle between s_z and -h_z) and the screw's band the part of its axis (tip to end,
// u in [0, length]) whose points lie at z in (-c1 sin theta - p, depth + c1 sin theta + p) of
// {h} (those whose cross-section can reach the hole's threaded slab 0 <= z <= depth, with a
// pitch to spare), X_hs is
//   in the domain     when theta <= kMaxTilt, the band is not empty and every point of it is
//                     within max_radial_offset() = hole major radius - screw minor radius of
//                     the hole axis (farther, the screw's core has cut through the hole's
//                     whole thread on one side). The wrench is the model's.
//   out of the hole   otherwise, when the screw's solid (radius c1 about its axis, tip to end)
//                     lies wholly at z <= 0 or wholly at z >= depth: the wrench is exactly
//                     zero, whatever the tilt or distance.
//   outside           otherwise (the thread in the hole, but the screw tilted past kMaxTilt or
//                     its axis too far off the hole's): the wrench is zero as well, so that a
//                     simulation that has gone astray gets finite forces (the plugin); the
//                     bindings refuse such a pose (ValueError).
// The test is symmetric about the hole axis: it depends on distances from it only. A pose
// with a NaN is out of the hole.
inline constexpr double kMaxTilt = kPi / 6.0;  // rad (30 deg): past it the sections fold over
// Twists: |v| <= kMaxLinearSpeed and |w| <= kMaxAngularSpeed. CalcThreadWrench scales a larger
// v or w down to its bound (a non-finite one to zero; the friction has long saturated there);
// the bindings refuse it.
inline constexpr double kMaxLinearSpeed = 1.0e3;   // m/s
inline constexpr double kMaxAngularSpeed = 1.0e4;  // rad/s

enum class PoseDomain { kInDomain, kOutOfHole, kOutside };

struct PoseDomainCheck {
  PoseDomain domain = PoseDomain::kOutOfHole;
  bool tilted = false;         // the tilt is past kMaxTilt (outside: the reason; else the
                               // radial offset is)
  double tilt = 0.0;           // theta (rad), in [0, pi] (full only)
  double radial_offset = 0.0;  // largest distance of the band from the hole axis (m), 0 if
                               // the band is empty (full only, or where the tilt is in range)
};

// Where X_hs lies (above). `full`: also work out the tilt and the radial offset for a message
// (CalcThreadWrench needs the domain only). (domain.cpp)
PoseDomainCheck CheckThreadPose(const ThreadModel& model, const Isometry3& X_hs,
                                bool full = true);

// The wrench of the hole on the screw at pose X_hs and twist V_hs (see the top of this file).
// Zero for a pose out of the domain (above; no by-product either). Assumes a rigid X_hs (the
// bindings check). Never allocates. (domain.cpp: the test, then the kernel in model.cpp)
void CalcThreadWrench(const ThreadModel& model, const Isometry3& X_hs, const Vector6& V_hs,
                      ThreadData* data, ThreadWrench* out);

// The wrench's kernels (section.hpp): "baseline" (any x86-64, or any other CPU), and
// "avx2-fma" (AVX2 and FMA) where the build and the CPU have it, 5-10 % faster and equal to
// rounding (FMA contraction), so a simulation's trajectory differs from the baseline's in
// the last bits and, over seconds of contact, visibly. ThreadKernels(): the ones this CPU
// runs; ThreadKernel(): the one in use, at start "baseline" (the same results on every
// x86-64 CPU), or the fastest with the environment variable SCREWSIM_THREAD_KERNEL=auto;
// SetThreadKernel("auto" | "baseline" | "avx2-fma") changes it for the whole process
// (std::invalid_argument for an unknown name or a kernel this CPU lacks).
std::vector<std::string> ThreadKernels();
std::string ThreadKernel();
void SetThreadKernel(const std::string& name);

// The baseline kernel works out its base sections' frames 4 at a time with AVX where the CPU
// has it, else 2 at a time: the same bits either way (so the baseline's results do not depend
// on the CPU). SetThreadFrameLanes(2 | 4) picks one for the whole process, for the test that
// compares them (std::invalid_argument for another number, or 4 on a CPU without AVX).
int ThreadFrameLanes();
void SetThreadFrameLanes(int lanes);

// One section, with everything the Python API shows (allocates; not for the physics loop).
struct ThreadSection {
  double phi = 0.0;
  std::vector<double> screw_rho, screw_z, hole_rho, hole_z;  // full profiles, z ascending
  // Regions: polygon k is vertices [region_start[k], region_start[k + 1]) of region_rho/_z,
  // counter-clockwise in (rho, z): up along the screw profile, down along the hole profile.
  std::vector<double> region_rho, region_z;
  std::vector<int> region_start;
  std::vector<double> region_area, region_rho_c, region_z_c;  // area (m^2), centroid (m)
  double overlap_area = 0.0;                                  // (m^2)
};

// Out of the domain (CheckThreadPose) the section has the hole's profile only: no screw
// profile and no region.
void CalcThreadSection(const ThreadModel& model, double phi, const Isometry3& X_hs,
                       ThreadSection* out);

namespace internal {
// The two above without the domain's test, for a pose in the domain and a twist within its
// bounds (model.cpp). The test lives in a file of its own (domain.cpp): code added to
// model.cpp moves GCC's inlining in the avx2-fma kernel, and with it where FMAs contract, so
// that kernel's last bits (docs/THREAD_MODEL.md, "Domain").
void CalcThreadWrenchInDomain(const ThreadModel& model, const Isometry3& X_hs,
                              const Vector6& V_hs, ThreadData* data, ThreadWrench* out);
void CalcThreadSectionInDomain(const ThreadModel& model, double phi, const Isometry3& X_hs,
                               ThreadSection* out);

// The compliance's two steps (compliance.cpp), on a kernel's force elements: per element
// area (q - o) in {s}, area, flank slope g and normal force (times `weight`: k V).
struct ElementArrays {
  const double *qx, *qy, *qz, *area, *g;
  double* normal;
  int n;
};
struct ComplianceFrame {
  Vector3 o, c;  // o = -R^T p_HoSo and c = R^T h_z, in {s}
  double p_z;    // the depth of So below the entry face (m)
  double kappa, s2, kappa2_s2;  // the lead per radian, the flank slope s^2, kappa^2 s^2
};
// The node shifts u (data->node_u, compliance_nodes) from the rigid forces of the elements
// (all of them, or the base sections' with the plain weights).
void SolveCompliance(const ThreadModel& model, const ComplianceFrame& f, const ElementArrays& e,
                     double weight, ThreadData* data);
// Scales the elements' normal forces by s_P (with `scale` and a solved system), and adds
// their axial forces to data->turn_load when data->record_turns.
void ApplyCompliance(const ThreadModel& model, const ComplianceFrame& f, const ElementArrays& e,
                     bool scale, ThreadData* data, ThreadWrench* out);
}  // namespace internal

}  // namespace screwsim::thread
