// Bindings of the thread-interaction model (cpp/include/screwsim/thread/model.hpp).
// Defensive layer: shapes, finiteness and rigidity of every pose, and the model's domain of
// every pose and twist (model.hpp, CheckThreadPose), are checked here, with the argument's
// name in the message; the core assumes valid input. Batch calls release the GIL.
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <pybind11/stl.h>

#include "common.hpp"
#include "screwsim/thread/model.hpp"

namespace screwsim::bind {

namespace {

using thread::CheckThreadPose;
using thread::PoseDomain;
using thread::ThreadData;
using thread::ThreadGeometry;
using thread::ThreadModel;
using thread::ThreadSection;
using thread::ThreadSettings;
using thread::ThreadWrench;

using Matrix4R = Eigen::Matrix<double, 4, 4, Eigen::RowMajor>;

// The model with the workspace its single (GIL-holding) calls use.
struct BoundThreadModel {
  ThreadModel model;
  ThreadData data;
  BoundThreadModel(const ThreadGeometry& screw, const ThreadGeometry& hole,
                   const ThreadSettings& settings)
      : model(screw, hole, settings), data(model) {}
};

std::string Num(double x) {
  std::ostringstream os;
  os.precision(6);
  os << x;
  return os.str();
}

// Throws ValueError unless m (4 x 4, row-major, finite already) is a rigid transform
// (orthonormal rotation, det +1, last row [0, 0, 0, 1]). The message names `base`, or
// `base[index]` for index >= 0, the name made only when it throws (wrench_batch checks every
// pose of a batch).
void CheckRigid(const char* base, py::ssize_t index, const double* m) {
  auto name = [&] {
    return index < 0 ? std::string(base) : std::string(base) + "[" + std::to_string(index) + "]";
  };
  if (std::abs(m[12]) > 1e-9 || std::abs(m[13]) > 1e-9 || std::abs(m[14]) > 1e-9 ||
      std::abs(m[15] - 1.0) > 1e-9) {
    throw py::value_error(name() + " must be a homogeneous transform with last row [0, 0, 0, 1], got [" +
                          Num(m[12]) + ", " + Num(m[13]) + ", " + Num(m[14]) + ", " +
                          Num(m[15]) + "]");
  }
  const Matrix4R M = Eigen::Map<const Matrix4R>(m);
  const Matrix3 R = M.topLeftCorner<3, 3>();
  const double err = (R.transpose() * R - Matrix3::Identity()).cwiseAbs().maxCoeff();
  const double det = R.determinant();
  if (!(err <= 1e-6) || !(det > 0.0)) {
    throw py::value_error(name() + " must be a rigid transform: its rotation block must be "
                          "orthonormal with determinant +1, got max|R^T R - I| = " + Num(err) +
                          ", det(R) = " + Num(det));
  }
}

Isometry3 ToPose(const double* m) {
  Isometry3 X;
  X.matrix() = Eigen::Map<const Matrix4R>(m);
  return X;
}

std::string Indexed(const char* base, py::ssize_t index) {
  return index < 0 ? std::string(base) : std::string(base) + "[" + std::to_string(index) + "]";
}

// Throws ValueError where the rigid pose X lies outside the model's domain (model.hpp,
// CheckThreadPose; a screw out of the hole is in order: its wrench is zero).
void CheckDomain(const ThreadModel& model, const char* base, py::ssize_t index,
                 const Isometry3& X) {
  if (CheckThreadPose(model, X, false).domain != PoseDomain::kOutside) return;
  const thread::PoseDomainCheck c = CheckThreadPose(model, X, true);
  const std::string head = Indexed(base, index) + " is outside the thread model's domain: ";
  if (c.tilted) {
    throw py::value_error(head + "the screw is tilted by " + Num(c.tilt) +
                          " rad from the hole axis with its thread in the hole (at most " +
                          Num(thread::kMaxTilt) + " rad, 30 deg)");
  }
  throw py::value_error(head + "the screw axis is " + Num(c.radial_offset) +
                        " m from the hole axis where the screw is in the hole (at most "
                        "hole.major_radius - screw.minor_radius = " +
                        Num(model.max_radial_offset()) + " m)");
}

// Throws ValueError unless the twist v (6, finite already) is within the model's bounds.
void CheckTwist(const char* base, py::ssize_t index, const double* v) {
  const Eigen::Map<const Vector6> V(v);
  const double lin = V.head<3>().stableNorm(), ang = V.tail<3>().stableNorm();
  if (lin <= thread::kMaxLinearSpeed && ang <= thread::kMaxAngularSpeed) return;
  throw py::value_error(Indexed(base, index) + " must have |v| <= " +
                        Num(thread::kMaxLinearSpeed) + " m/s and |w| <= " +
                        Num(thread::kMaxAngularSpeed) +
                        " rad/s (the thread model's domain), got |v| = " + Num(lin) +
                        " m/s, |w| = " + Num(ang) + " rad/s");
}

// (the domain is checked after the twist's shape, CheckDomain)
Isometry3 AsPose(const py::handle& obj) {
  auto a = as_array("X_hs", obj, 4, 4);
  CheckRigid("X_hs", -1, a.data());
  return ToPose(a.data());
}

Vector6 AsTwist(const py::handle& obj) {
  if (obj.is_none()) return Vector6::Zero();
  const Vector6 V = as_vec<6>("V_hs", obj);
  CheckTwist("V_hs", -1, V.data());
  return V;
}

const char* DomainName(PoseDomain d) {
  switch (d) {
    case PoseDomain::kInDomain:
      return "in_domain";
    case PoseDomain::kOutOfHole:
      return "out_of_hole";
    case PoseDomain::kOutside:
      break;
  }
  return "outside";
}

py::array_t<double> ToArray(const Vector6& v) {
  py::array_t<double> a(6);
  std::copy(v.data(), v.data() + 6, a.mutable_data());
  return a;
}

py::array_t<double> ToArray3(const Vector3& v) {
  py::array_t<double> a(3);
  std::copy(v.data(), v.data() + 3, a.mutable_data());
  return a;
}

// (n, 2) array of (rho, z) rows.
py::array_t<double> Profile(const double* rho, const double* z, size_t n) {
  py::array_t<double> a({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(2)});
  auto w = a.mutable_unchecked<2>();
  for (size_t i = 0; i < n; ++i) {
    w(i, 0) = rho[i];
    w(i, 1) = z[i];
  }
  return a;
}

ArrayD AsStack(const char* name, const py::handle& obj, py::ssize_t rows, py::ssize_t cols,
               const char* shape_text) {
  ArrayD a = to_array(name, obj);
  const bool ok = cols == 0 ? (a.ndim() == 2 && a.shape(1) == rows)
                            : (a.ndim() == 3 && a.shape(1) == rows && a.shape(2) == cols);
  if (!ok) {
    throw py::value_error(std::string(name) + " must have shape " + shape_text + ", got " +
                          shape_str(a));
  }
  if (!all_finite(a.data(), a.size())) throw py::value_error(std::string(name) + " must be finite");
  return a;
}

py::dict Details(const ThreadWrench& w) {
  py::dict d;
  d["wrench"] = ToArray(w.F_s_h);
  d["normal_force"] = ToArray3(w.normal_force_h);
  d["friction_force"] = ToArray3(w.friction_force_h);
  d["normal_sum"] = w.normal_sum;
  d["friction_sum"] = w.friction_sum;
  d["overlap_volume"] = w.overlap_volume;
  d["contact_radius"] = w.contact_radius;
  d["pieces"] = w.pieces;
  d["refined_intervals"] = w.refined_intervals;
  d["elastic_shift"] = w.elastic_shift;
  return d;
}

}  // namespace

void bind_thread(py::module_& m) {
  py::dict defaults;
  defaults["stiffness"] = thread::kDefaultStiffness;
  defaults["friction"] = thread::kDefaultFriction;
  defaults["slip_velocity"] = thread::kDefaultSlipVelocity;
  defaults["sections"] = thread::kDefaultSections;
  defaults["refine"] = thread::kDefaultRefine;
  defaults["hole_scale"] = thread::kDefaultHoleScale;
  defaults["elastic_modulus"] = thread::kSteelModulus;
  defaults["part_outer_scale"] = thread::kPartOuterScale;
  m.attr("THREAD_DEFAULTS") = defaults;
  py::dict domain;
  domain["max_tilt"] = thread::kMaxTilt;
  domain["max_linear_speed"] = thread::kMaxLinearSpeed;
  domain["max_angular_speed"] = thread::kMaxAngularSpeed;
  m.attr("THREAD_DOMAIN") = domain;
  m.def("thread_kernels", &thread::ThreadKernels,
        "The wrench kernels this CPU runs (model.hpp ThreadKernels).");
  m.def("thread_kernel", &thread::ThreadKernel, "The wrench kernel in use.");
  m.def("set_thread_kernel", &thread::SetThreadKernel, py::arg("name"),
        "Choose the wrench kernel: 'auto', 'baseline' or 'avx2-fma' (ValueError otherwise).");
  m.def("_thread_frame_lanes", &thread::ThreadFrameLanes,
        "The baseline kernel's lanes for the base frames (model.hpp SetThreadFrameLanes).");
  m.def("_set_thread_frame_lanes", &thread::SetThreadFrameLanes, py::arg("lanes"),
        "Force the baseline kernel's base frames to 2 (SSE2) or 4 (AVX) lanes; for tests.");

  py::class_<ThreadGeometry>(m, "ThreadGeometry", "Thread geometry (SI); see thread/geometry.hpp.")
      .def(py::init([](double pitch, double major_radius, double minor_radius, double length) {
             ThreadGeometry g;
             g.pitch = pitch;
             g.major_radius = major_radius;
             g.minor_radius = minor_radius;
             g.length = length;
             return g;
           }),
           py::kw_only(), py::arg("pitch"), py::arg("major_radius"), py::arg("minor_radius"),
           py::arg("length"))
      .def_readonly("pitch", &ThreadGeometry::pitch)
      .def_readonly("major_radius", &ThreadGeometry::major_radius)
      .def_readonly("minor_radius", &ThreadGeometry::minor_radius)
      .def_readonly("length", &ThreadGeometry::length)
      .def_property_readonly("flank_angle", &ThreadGeometry::flank_angle);

  py::class_<BoundThreadModel>(m, "ThreadModel",
                               "The thread-interaction model (see thread/model.hpp).")
      .def(py::init([](const ThreadGeometry& screw, const ThreadGeometry& hole, double stiffness,
                       double friction, double slip_velocity, double damping, int sections,
                       int refine, bool compliance, double elastic_modulus,
                       double part_outer_radius) {
             ThreadSettings s;
             s.stiffness = stiffness;
             s.friction = friction;
             s.slip_velocity = slip_velocity;
             s.damping = damping;
             s.sections = sections;
             s.refine = refine;
             s.compliance = compliance;
             s.elastic_modulus = elastic_modulus;
             s.part_outer_radius = part_outer_radius;
             try {
               return new BoundThreadModel(screw, hole, s);
             } catch (const std::invalid_argument& e) {
               throw py::value_error(e.what());
             }
           }),
           py::kw_only(), py::arg("screw"), py::arg("hole"),
           py::arg("stiffness") = thread::kDefaultStiffness,
           py::arg("friction") = thread::kDefaultFriction,
           py::arg("slip_velocity") = thread::kDefaultSlipVelocity, py::arg("damping") = 0.0,
           py::arg("sections") = thread::kDefaultSections,
           py::arg("refine") = thread::kDefaultRefine, py::arg("compliance") = false,
           py::arg("elastic_modulus") = thread::kSteelModulus,
           py::arg("part_outer_radius") = 0.0)
      .def_property_readonly("screw", [](const BoundThreadModel& b) { return b.model.screw(); })
      .def_property_readonly("hole", [](const BoundThreadModel& b) { return b.model.hole(); })
      .def_property_readonly("stiffness",
                             [](const BoundThreadModel& b) { return b.model.settings().stiffness; })
      .def_property_readonly("friction",
                             [](const BoundThreadModel& b) { return b.model.settings().friction; })
      .def_property_readonly(
          "slip_velocity", [](const BoundThreadModel& b) { return b.model.settings().slip_velocity; })
      .def_property_readonly("damping",
                             [](const BoundThreadModel& b) { return b.model.settings().damping; })
      .def_property_readonly("sections", [](const BoundThreadModel& b) { return b.model.sections(); })
      .def_property_readonly("refine", [](const BoundThreadModel& b) { return b.model.refine(); })
      .def_property_readonly("compliance",
                             [](const BoundThreadModel& b) { return b.model.settings().compliance; })
      .def_property_readonly(
          "elastic_modulus",
          [](const BoundThreadModel& b) { return b.model.settings().elastic_modulus; })
      .def_property_readonly("part_outer_radius",
                             [](const BoundThreadModel& b) { return b.model.part_outer_radius(); })
      .def_property_readonly("shank_area",
                             [](const BoundThreadModel& b) { return b.model.shank_area(); })
      .def_property_readonly("part_area",
                             [](const BoundThreadModel& b) { return b.model.part_area(); })
      .def_property_readonly("series_compliance",
                             [](const BoundThreadModel& b) { return b.model.series_compliance(); })
      .def_property_readonly("strip_height",
                             [](const BoundThreadModel& b) { return b.model.strip_height(); })
      .def(
          "turn_loads",
          [](BoundThreadModel& b, const py::handle& X_hs, const py::handle& V_hs) {
            const Isometry3 X = AsPose(X_hs);
            const Vector6 V = AsTwist(V_hs);
            CheckDomain(b.model, "X_hs", -1, X);
            ThreadWrench w;
            std::fill(b.data.turn_load.begin(), b.data.turn_load.end(), 0.0);
            b.data.record_turns = true;
            thread::CalcThreadWrench(b.model, X, V, &b.data, &w);
            b.data.record_turns = false;
            py::array_t<double> out(static_cast<py::ssize_t>(b.data.turn_load.size()));
            std::copy(b.data.turn_load.begin(), b.data.turn_load.end(), out.mutable_data());
            return out;
          },
          py::arg("X_hs"), py::arg("V_hs") = py::none(),
          "Axial force (N, along h_z) of the flanks per turn of the hole below its entry face.")
      .def_property_readonly("axial_free_play",
                             [](const BoundThreadModel& b) { return b.model.axial_free_play(); })
      .def_property_readonly("max_radial_offset",
                             [](const BoundThreadModel& b) { return b.model.max_radial_offset(); })
      .def(
          "wrench",
          [](BoundThreadModel& b, const py::handle& X_hs, const py::handle& V_hs) {
            const Isometry3 X = AsPose(X_hs);
            const Vector6 V = AsTwist(V_hs);
            CheckDomain(b.model, "X_hs", -1, X);
            ThreadWrench w;
            thread::CalcThreadWrench(b.model, X, V, &b.data, &w);
            return ToArray(w.F_s_h);
          },
          py::arg("X_hs"), py::arg("V_hs") = py::none(),
          "Wrench (6,) [f; tau] of the hole on the screw, in {h}, torque about So.")
      .def(
          "wrench_details",
          [](BoundThreadModel& b, const py::handle& X_hs, const py::handle& V_hs) {
            const Isometry3 X = AsPose(X_hs);
            const Vector6 V = AsTwist(V_hs);
            CheckDomain(b.model, "X_hs", -1, X);
            ThreadWrench w;
            thread::CalcThreadWrench(b.model, X, V, &b.data, &w);
            return Details(w);
          },
          py::arg("X_hs"), py::arg("V_hs") = py::none())
      .def(
          "wrench_batch",
          [](const BoundThreadModel& b, const py::handle& X_hs, const py::handle& V_hs) {
            ArrayD X = AsStack("X_hs", X_hs, 4, 4, "(n, 4, 4)");
            const py::ssize_t n = X.shape(0);
            ArrayD V = null_array();  // (V_hs None: stays null)
            if (!V_hs.is_none()) {
              V = AsStack("V_hs", V_hs, 6, 0, "(n, 6)");
              if (V.shape(0) != n) {
                throw py::value_error("V_hs must have shape (" + std::to_string(n) +
                                      ", 6) to match X_hs, got " + shape_str(V));
              }
            }
            const double* xp = X.data();
            for (py::ssize_t i = 0; i < n; ++i) CheckRigid("X_hs", i, xp + 16 * i);
            const double* vp = V_hs.is_none() ? nullptr : V.data();
            for (py::ssize_t i = 0; vp != nullptr && i < n; ++i) CheckTwist("V_hs", i, vp + 6 * i);
            for (py::ssize_t i = 0; i < n; ++i) {
              CheckDomain(b.model, "X_hs", i, ToPose(xp + 16 * i));
            }
            py::array_t<double> out({n, static_cast<py::ssize_t>(6)});
            double* op = out.mutable_data();
            {
              py::gil_scoped_release release;
              ThreadData data(b.model);
              ThreadWrench w;
              for (py::ssize_t i = 0; i < n; ++i) {
                const Vector6 V6 = vp ? Vector6(Eigen::Map<const Vector6>(vp + 6 * i))
                                      : Vector6::Zero();
                thread::CalcThreadWrench(b.model, ToPose(xp + 16 * i), V6, &data, &w);
                std::copy(w.F_s_h.data(), w.F_s_h.data() + 6, op + 6 * i);
              }
            }
            return out;
          },
          py::arg("X_hs"), py::arg("V_hs") = py::none(),
          "Wrenches (n, 6) for poses (n, 4, 4) and twists (n, 6); releases the GIL.")
      .def(
          "section",
          [](const BoundThreadModel& b, double phi, const py::handle& X_hs) {
            const Isometry3 X = AsPose(X_hs);
            CheckDomain(b.model, "X_hs", -1, X);
            ThreadSection s;
            thread::CalcThreadSection(b.model, as_finite("phi", phi), X, &s);
            py::dict d;
            d["phi"] = s.phi;
            d["screw_profile"] = Profile(s.screw_rho.data(), s.screw_z.data(), s.screw_rho.size());
            d["hole_profile"] = Profile(s.hole_rho.data(), s.hole_z.data(), s.hole_rho.size());
            py::list regions;
            for (size_t k = 0; k + 1 < s.region_start.size(); ++k) {
              const int a = s.region_start[k], e = s.region_start[k + 1];
              regions.append(Profile(s.region_rho.data() + a, s.region_z.data() + a, e - a));
            }
            d["regions"] = regions;
            d["region_areas"] = py::array_t<double>(s.region_area.size(), s.region_area.data());
            d["region_centroids"] =
                Profile(s.region_rho_c.data(), s.region_z_c.data(), s.region_rho_c.size());
            d["overlap_area"] = s.overlap_area;
            return d;
          },
          py::arg("phi"), py::arg("X_hs"))
      .def(
          "_wrench_batch_native",
          [](const BoundThreadModel& b, const py::handle& X_hs, const py::handle& V_hs,
             bool domain) {
            ArrayD X = AsStack("X_hs", X_hs, 4, 4, "(n, 4, 4)");
            ArrayD V = AsStack("V_hs", V_hs, 6, 0, "(n, 6)");
            const py::ssize_t n = X.shape(0);
            if (V.shape(0) != n) throw py::value_error("V_hs must have one twist per pose");
            for (py::ssize_t i = 0; i < n; ++i) CheckRigid("X_hs", i, X.data() + 16 * i);
            py::array_t<double> out({n, static_cast<py::ssize_t>(6)});
            ThreadData data(b.model);
            ThreadWrench w;
            for (py::ssize_t i = 0; i < n; ++i) {
              const Isometry3 Xi = ToPose(X.data() + 16 * i);
              const Eigen::Map<const Vector6> Vi(V.data() + 6 * i);
              if (domain) {
                thread::CalcThreadWrench(b.model, Xi, Vi, &data, &w);
              } else {
                thread::internal::CalcThreadWrenchInDomain(b.model, Xi, Vi, &data, &w);
              }
              std::copy(w.F_s_h.data(), w.F_s_h.data() + 6, out.mutable_data() + 6 * i);
            }
            return out;
          },
          py::arg("X_hs"), py::arg("V_hs"), py::arg("domain") = true,
          "For tests: the C++ entry point without this binding's checks of the domain and the "
          "twist, CalcThreadWrench as the simulation's plugin calls it (zero out of the domain, "
          "a twist past its bounds scaled down), or with domain=False the kernels alone "
          "(model.hpp internal::; e.g. on the poses of their scalar fall-backs, which no pose "
          "in the domain takes: rigid poses near the hole and twists within the bounds only).")
      .def(
          "pose_domain",
          [](const BoundThreadModel& b, const py::handle& X_hs) {
            auto a = as_array("X_hs", X_hs, 4, 4);
            CheckRigid("X_hs", -1, a.data());
            const thread::PoseDomainCheck c = CheckThreadPose(b.model, ToPose(a.data()), true);
            py::dict d;
            d["domain"] = DomainName(c.domain);
            d["tilt"] = c.tilt;
            d["radial_offset"] = c.radial_offset;
            return d;
          },
          py::arg("X_hs"),
          "Where the rigid pose X_hs lies (model.hpp CheckThreadPose): a dict with 'domain' "
          "('in_domain', 'out_of_hole' or 'outside'), 'tilt' (rad) and 'radial_offset' (m).");
}

}  // namespace screwsim::bind
