# Builds the native MuJoCo engine plugin of admittance-bench (admittance_bench/plugin/compliant_env.c)
# against the headers and libmujoco shipped in the mujoco wheel, and installs it, together with the
# Baxter model files, into the wheel. Driven by scikit-build-core (pyproject.toml).
cmake_minimum_required(VERSION 3.18)
project(admittance_bench_plugin LANGUAGES C)

find_package(Python COMPONENTS Interpreter REQUIRED)

# Locate the mujoco package without importing it (importing it would load the entry-point plugins).
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import importlib.util as u; print(u.find_spec('mujoco').submodule_search_locations[0])"
  OUTPUT_VARIABLE MUJOCO_PKG_DIR
  OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE MUJOCO_FIND_RESULT)
if(NOT MUJOCO_FIND_RESULT EQUAL 0 OR NOT EXISTS "${MUJOCO_PKG_DIR}/include/mujoco/mujoco.h")
  message(FATAL_ERROR "mujoco Python package with headers not found (got '${MUJOCO_PKG_DIR}'); "
                      "install mujoco==4.0.1 into the build environment")
endif()
file(GLOB MUJOCO_LIBRARY "${MUJOCO_PKG_DIR}/libmujoco.so.*")
list(LENGTH MUJOCO_LIBRARY _n_libs)
if(NOT _n_libs EQUAL 1)
  message(FATAL_ERROR "expected exactly one libmujoco.so.* in ${MUJOCO_PKG_DIR}, found: ${MUJOCO_LIBRARY}")
endif()
message(STATUS "MuJoCo package: ${MUJOCO_PKG_DIR} (${MUJOCO_LIBRARY})")

add_library(compliant_env SHARED admittance_bench/plugin/compliant_env.c)
target_include_directories(compliant_env PRIVATE "${MUJOCO_PKG_DIR}/include")
target_link_libraries(compliant_env PRIVATE "${MUJOCO_LIBRARY}" m)
target_compile_options(compliant_env PRIVATE -O2 -Wall -Wextra -Werror=implicit-function-declaration)
# Installed as site-packages/admittance_bench/plugin/libcompliant_env.so; libmujoco lives in
# site-packages/mujoco. RUNPATH (new dtags), so LD_LIBRARY_PATH still wins for debugging.
set_target_properties(compliant_env PROPERTIES
  C_STANDARD 11
  C_VISIBILITY_PRESET hidden
  INSTALL_RPATH "$ORIGIN/../../mujoco"
  BUILD_RPATH "${MUJOCO_PKG_DIR}")
target_link_options(compliant_env PRIVATE "-Wl,--enable-new-dtags")

install(TARGETS compliant_env LIBRARY DESTINATION admittance_bench/plugin)
install(DIRECTORY baxter_assets/ DESTINATION admittance_bench/baxter_assets
        PATTERN "__pycache__" EXCLUDE PATTERN "*.pyc" EXCLUDE)
# The Hydra config folder, so that an installed wheel runs `admittance-bench` without the sources.
install(DIRECTORY configs/ DESTINATION admittance_bench/configs)
