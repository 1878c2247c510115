// Bindings of the thread-interaction model (filled in by the thread-model work, issue 3).
#include "common.hpp"

namespace screwsim::bind {

void bind_thread(py::module_&) {}

}  // namespace screwsim::bind
