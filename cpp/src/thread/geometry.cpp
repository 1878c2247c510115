#include "screwsim/thread/geometry.hpp"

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

void RequirePositive(const std::string& name, double v) {
  if (!(std::isfinite(v) && v > 0.0)) {
    throw std::invalid_argument(name + " must be a finite number > 0, got " + Num(v));
  }
}
}  // namespace

void ValidateThreadGeometry(const ThreadGeometry& g, const std::string& name) {
  RequirePositive(name + ".pitch", g.pitch);
  RequirePositive(name + ".major_radius", g.major_radius);
  RequirePositive(name + ".length", g.length);
  if (!(std::isfinite(g.minor_radius) && g.minor_radius > 0.0 &&
        g.minor_radius < g.major_radius)) {
    throw std::invalid_argument(name + ".minor_radius must be in (0, major_radius=" +
                                Num(g.major_radius) + "), got " + Num(g.minor_radius));
  }
  if (!(g.length / g.pitch <= kMaxTurns)) {
    throw std::invalid_argument(name + ".length / " + name + ".pitch must be at most " + Num(kMaxTurns) +
                                " turns, got " + Num(g.length / g.pitch));
  }
}

ThreadGeometry TappedHole(const ThreadGeometry& screw, double scale, double depth) {
  if (!(std::isfinite(scale) && scale > 1.0)) {
    throw std::invalid_argument("scale must be a finite number > 1, got " + Num(scale));
  }
  ThreadGeometry h = screw;
  h.major_radius = scale * screw.major_radius;
  h.minor_radius = scale * screw.minor_radius;
  h.length = depth;
  return h;
}

}  // namespace screwsim::thread
