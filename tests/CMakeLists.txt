find_package(GTest REQUIRED)
include(GoogleTest)

# Tiers 1-3 (maths properties, components with fakes, replay of committed captures): one binary
# per module, tests/unit/<module>/ -> nightsky_<module>_tests, linking only that module (the ones
# below it come with it), so the layer guard (include/nightsky/<module>/layer.hpp) applies to the
# tests as to the code: a test that includes a higher module's header fails to build. A test that
# needs modules no single one links (e.g. an estimator test on a night the simulator generates)
# lives in tests/unit/integration, whose binary links what those tests name.
# tests/support: the shared helpers (each includes only the modules its users link), the test
# data and source paths, GoogleTest, and ERFA (the reference computations call it directly).
add_library(nightsky_test_support INTERFACE)
target_include_directories(nightsky_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(nightsky_test_support INTERFACE
  NIGHTSKY_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  NIGHTSKY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(nightsky_test_support INTERFACE nightsky_warnings GTest::gtest_main
                      nlohmann_json::nlohmann_json PkgConfig::ERFA)

# The headers (nearly) every test parses, precompiled once for all the test binaries: a test
# file's own includes still say what it uses, this only saves the compiler re-reading them. The
# first test binary builds the header, the others reuse it (REUSE_FROM): the binaries differ only
# in -D macros (the NIGHTSKY_LAYER_* ones, spdlog's) that none of these headers mentions, which
# is the condition for GCC to accept a precompiled header. What it saves per test file:
# docs/performance.md (build times).
option(NIGHTSKY_TEST_PCH "Precompile the test binaries' common headers" ON)
set(NIGHTSKY_TEST_PCH_HEADERS <gtest/gtest.h> <nlohmann/json.hpp> <Eigen/Core> <Eigen/Geometry>
    <filesystem> <fstream> <optional> <sstream> <string> <vector>)
# GCC 12 loses the system-header mark of libstdc++'s inlined string code through a precompiled
# header, so its known false positives (-Warray-bounds, -Wstringop-overflow on std::string's
# operator+, GCC bugs 105329 and 105651) would fail the -Werror build of the tests; they are
# turned off for the test binaries only, never for the code the tests test.
set(NIGHTSKY_TEST_PCH_OPTIONS $<$<CXX_COMPILER_ID:GNU>:-Wno-array-bounds -Wno-stringop-overflow -Wno-restrict>)
set(NIGHTSKY_TEST_PCH_DONOR "")
# The test files of a binary compiled a few at a time as one unit (CMake's unity build): most of
# a test file's compile time is the headers and GoogleTest's templates it shares with the others
# (docs/performance.md, build times). Each file keeps its own anonymous namespace for its
# helpers; a file whose helpers would collide with another's is marked
# SKIP_UNITY_BUILD_INCLUSION below and compiled alone.
option(NIGHTSKY_TEST_UNITY "Compile each test binary's files in batches (unity build)" ON)
set(NIGHTSKY_TEST_UNITY_BATCH 6)
set_source_files_properties(
  e2e/daemon_full_disk_test.cpp e2e/package_test.cpp unit/config/config_test.cpp
  unit/daemon/dusk_crossings_test.cpp unit/daemon/operator_warnings_test.cpp
  unit/estimator/variance_interval_test.cpp
  unit/pipeline/capture_zstd_test.cpp unit/pipeline/clock_segments_test.cpp
  unit/pipeline/replay_test.cpp unit/pipeline/session_capture_test.cpp
  PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
function(nightsky_test_pch target)
  if(NIGHTSKY_TEST_UNITY)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE BATCH
                          UNITY_BUILD_BATCH_SIZE ${NIGHTSKY_TEST_UNITY_BATCH})
  endif()
  if(NOT NIGHTSKY_TEST_PCH)
    return()
  endif()
  target_compile_options(${target} PRIVATE ${NIGHTSKY_TEST_PCH_OPTIONS})
  if(NIGHTSKY_TEST_PCH_DONOR)
    target_precompile_headers(${target} REUSE_FROM ${NIGHTSKY_TEST_PCH_DONOR})
  else()
    target_precompile_headers(${target} PRIVATE ${NIGHTSKY_TEST_PCH_HEADERS})
    set(NIGHTSKY_TEST_PCH_DONOR ${target} PARENT_SCOPE)
  endif()
endfunction()

# nightsky_unit_tests(<dir> [PROCESSORS n] <libraries>...): tests/unit/<dir>/*.cpp ->
# nightsky_<dir>_tests; PROCESSORS: the ctest slots each of its tests takes (default 1).
function(nightsky_unit_tests dir)
  cmake_parse_arguments(U "" "PROCESSORS" "" ${ARGN})
  if(NOT U_PROCESSORS)
    set(U_PROCESSORS 1)
  endif()
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/${dir}/*.cpp)
  add_executable(nightsky_${dir}_tests ${sources})
  target_link_libraries(nightsky_${dir}_tests PRIVATE ${U_UNPARSED_ARGUMENTS} nightsky_test_support)
  gtest_discover_tests(nightsky_${dir}_tests DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 600 PROCESSORS ${U_PROCESSORS})
  nightsky_test_pch(nightsky_${dir}_tests)
  set(NIGHTSKY_TEST_PCH_DONOR ${NIGHTSKY_TEST_PCH_DONOR} PARENT_SCOPE)
endfunction()

# Bottom up, as the modules are (CMakeLists.txt at the top).
nightsky_unit_tests(core nightsky::core)
nightsky_unit_tests(stats nightsky::stats)
nightsky_unit_tests(earth nightsky::earth)
nightsky_unit_tests(acquisition nightsky::acquisition)
nightsky_unit_tests(estimator PROCESSORS 2 nightsky::estimator)
nightsky_unit_tests(protocol nightsky::protocol)
nightsky_unit_tests(capture nightsky::capture)
nightsky_unit_tests(pipeline nightsky::pipeline)
nightsky_unit_tests(config nightsky::config)
nightsky_unit_tests(report nightsky::report)
nightsky_unit_tests(control nightsky::control)
nightsky_unit_tests(sim nightsky::sim)
nightsky_unit_tests(daemon nightsky::daemon)
# Across modules: the simulator's nights fed to the estimator, the pipeline, the campaigns, the
# joint replay and the daemon's request engine; the pipeline's mark log rendered by control.
# Whole simulated nights computed flat out (the campaign ones on every core): each test takes two
# of ctest's slots, so that run-tests.sh's twice-the-cores slots (most end-to-end tests wait on a
# pty or a daemon) never put more than two of these on the two cores.
nightsky_unit_tests(integration PROCESSORS 2 nightsky::report nightsky::daemon nightsky::sim)
# Every directory of tests/unit has its binary (a new one must be added above).
file(GLOB NIGHTSKY_UNIT_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/unit/*)
foreach(d ${NIGHTSKY_UNIT_DIRS})
  get_filename_component(n ${d} NAME)
  if(IS_DIRECTORY ${d} AND NOT TARGET nightsky_${n}_tests)
    message(FATAL_ERROR "tests/unit/${n} has no test binary: add nightsky_unit_tests(${n} ...) in tests/CMakeLists.txt")
  endif()
endforeach()

# Tier 4: the real binaries, over pseudo-terminals and sockets.
file(GLOB_RECURSE NIGHTSKY_E2E_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/*.cpp)
if(NIGHTSKY_E2E_TESTS)
  add_executable(nightsky_e2e_tests ${NIGHTSKY_E2E_TESTS})
  target_link_libraries(nightsky_e2e_tests PRIVATE nightsky::daemon nightsky::report nightsky::sim nightsky_test_support)
  target_compile_definitions(nightsky_e2e_tests PRIVATE
    NIGHTSKY_BIN_DIR="${PROJECT_BINARY_DIR}"
    NIGHTSKY_HARDENED_BUILD=$<BOOL:$<AND:$<BOOL:${NIGHTSKY_HARDENING}>,$<NOT:$<BOOL:${NIGHTSKY_SANITIZE}>>,$<NOT:$<BOOL:${NIGHTSKY_FUZZ}>>>>)
  # Most end-to-end tests wait on a daemon, a pty or a browser and run beside the others. Those
  # that measure the daemon's timing at 10-20 Hz (and the libfaketime ones, whose preloaded clock
  # slows every call) run alone; the package tests share the build directory's CPack tree.
  set(NIGHTSKY_E2E_ALONE
      "JointLive.*:DaemonAcquisition.*:DaemonSessionsFlood.*:DaemonClockStep.*:DaemonClockRange.*:Probe.FragmentGivenToNightskydGetsTheInjectedNoiseBack")
  gtest_discover_tests(nightsky_e2e_tests DISCOVERY_TIMEOUT 60
                       TEST_FILTER "-${NIGHTSKY_E2E_ALONE}:Package*"
                       PROPERTIES TIMEOUT 900)
  gtest_discover_tests(nightsky_e2e_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "Package*"
                       PROPERTIES TIMEOUT 900 RESOURCE_LOCK cpack)
  gtest_discover_tests(nightsky_e2e_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "${NIGHTSKY_E2E_ALONE}"
                       PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
  nightsky_test_pch(nightsky_e2e_tests)
endif()

# The build enforces the layers (docs/architecture.md).
add_subdirectory(layering)

# No function in the library is over 100 lines (tools/check-function-length.py: src/lib and
# include).
add_test(NAME function_length
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tools/check-function-length.py
                 --root ${PROJECT_SOURCE_DIR})

# The monitoring files the package ships (docs/monitoring.md): the dashboard's and the rules'
# queries name only exported metrics; promtool checks the rules (skipped without promtool).
add_test(NAME monitoring_dashboard
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/package/monitoring_check.py
                 ${PROJECT_SOURCE_DIR} dashboard)
find_program(NIGHTSKY_PROMTOOL promtool)
add_test(NAME monitoring_rules
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/package/monitoring_check.py
                 ${PROJECT_SOURCE_DIR} rules "${NIGHTSKY_PROMTOOL}")
set_tests_properties(monitoring_rules PROPERTIES SKIP_RETURN_CODE 77)

# The package's life on a machine: install, enable an instance, upgrade, remove, purge, with the
# real dpkg and maintainer scripts in a throw-away copy-on-write view of this machine
# (tests/package/lifecycle_test.sh; needs root, skipped otherwise).
add_test(NAME package_lifecycle
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package/lifecycle_test.sh ${CMAKE_CPACK_COMMAND}
                 ${PROJECT_BINARY_DIR} ${PROJECT_VERSION})
set_tests_properties(package_lifecycle PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600 RESOURCE_LOCK cpack)
