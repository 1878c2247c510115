cmake_minimum_required(VERSION 3.20)
project(screwsim VERSION ${SKBUILD_PROJECT_VERSION} LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

# --- Eigen: from the cmeel-eigen wheel (build requirement); Debian's
# libeigen3-dev is the documented fallback (found by the same find_package).
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
  OUTPUT_VARIABLE SCREWSIM_CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE _cmeel_rc ERROR_QUIET)
if(_cmeel_rc EQUAL 0 AND SCREWSIM_CMEEL_PREFIX)
  list(APPEND CMAKE_PREFIX_PATH "${SCREWSIM_CMEEL_PREFIX}")
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# --- MuJoCo: the PyPI wheel ships include/ and a versioned libmujoco.so.X.Y.Z,
# with no CMake config. Link that exact file and load it through RPATH from the
# installed mujoco package (the same file the Python bindings load).
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
    "import mujoco, os; print(os.path.dirname(mujoco.HEADERS_DIR)); print(os.path.dirname(mujoco.__file__)); print(mujoco.__version__)"
  OUTPUT_VARIABLE _mj_out OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _mj_rc)
if(NOT _mj_rc EQUAL 0)
  message(FATAL_ERROR "screwsim: cannot import mujoco in the build environment")
endif()
string(REPLACE "\n" ";" _mj_list "${_mj_out}")
list(GET _mj_list 0 MUJOCO_INCLUDE_DIR)
list(GET _mj_list 1 MUJOCO_PACKAGE_DIR)
list(GET _mj_list 2 MUJOCO_VERSION)
set(MUJOCO_LIBRARY "${MUJOCO_PACKAGE_DIR}/libmujoco.so.${MUJOCO_VERSION}")
if(NOT EXISTS "${MUJOCO_LIBRARY}")
  message(FATAL_ERROR "screwsim: ${MUJOCO_LIBRARY} not found: the mujoco wheel must ship libmujoco")
endif()
message(STATUS "screwsim: MuJoCo ${MUJOCO_VERSION} from ${MUJOCO_PACKAGE_DIR}")
add_library(mujoco::mujoco SHARED IMPORTED)
set_target_properties(mujoco::mujoco PROPERTIES
  IMPORTED_LOCATION "${MUJOCO_LIBRARY}"
  IMPORTED_SONAME "libmujoco.so.${MUJOCO_VERSION}"
  INTERFACE_INCLUDE_DIRECTORIES "${MUJOCO_INCLUDE_DIR}")

# --- the core: pure maths (thread model, control laws) sees Eigen only; the
# sim/ layer is the one MuJoCo adapter.
file(GLOB_RECURSE SCREWSIM_CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/cpp/src/*.cpp")
add_library(screwsim_core STATIC ${SCREWSIM_CORE_SOURCES})
target_include_directories(screwsim_core PUBLIC "${CMAKE_SOURCE_DIR}/cpp/include")
target_link_libraries(screwsim_core PUBLIC Eigen3::Eigen mujoco::mujoco)
target_compile_options(screwsim_core PRIVATE -Wall -Wextra)
target_compile_definitions(screwsim_core PUBLIC EIGEN_MPL2_ONLY)

file(GLOB SCREWSIM_BINDING_SOURCES CONFIGURE_DEPENDS "${CMAKE_SOURCE_DIR}/bindings/*.cpp")
python_add_library(_core MODULE ${SCREWSIM_BINDING_SOURCES} WITH_SOABI)
target_link_libraries(_core PRIVATE screwsim_core pybind11::headers)
target_compile_definitions(_core PRIVATE SCREWSIM_VERSION_INFO="${PROJECT_VERSION}")
# Load the libmujoco that sits in the installed mujoco package next to us.
set_target_properties(_core PROPERTIES
  INSTALL_RPATH "$ORIGIN/../mujoco"
  BUILD_WITH_INSTALL_RPATH ON)

install(TARGETS _core LIBRARY DESTINATION screwsim)
install(DIRECTORY "${CMAKE_SOURCE_DIR}/models/" DESTINATION screwsim/models)
