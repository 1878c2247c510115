// screwsim._core: the private native module. The public API is the Python package.
#include "common.hpp"
#include "screwsim/sim/plugins.hpp"

#ifndef SCREWSIM_VERSION_INFO
#define SCREWSIM_VERSION_INFO "dev"
#endif

PYBIND11_MODULE(_core, m) {
  m.doc() = "screwsim native core (private; use the screwsim package)";
  m.attr("__version__") = SCREWSIM_VERSION_INFO;
  // The MuJoCo headers this module was compiled against, and the library it loaded.
  m.attr("MJ_VERSION_HEADER") = mjVERSION_HEADER;
  m.def("mj_version", [] { return mj_version(); }, "mj_version() of the loaded libmujoco");
  // engine plugins must be registered before a model that uses them is compiled
  screwsim::register_plugins();
  m.attr("FRICTION_PLUGIN") = screwsim::kFrictionPluginName;
  m.attr("THREAD_PLUGIN") = screwsim::kThreadPluginName;
  screwsim::bind::bind_sim(m);
  screwsim::bind::bind_control(m);
  screwsim::bind::bind_thread(m);
}
