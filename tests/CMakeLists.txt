find_package(GTest REQUIRED)
include(GoogleTest)

# Tiers 1-3 (maths properties, components with fakes, replay of committed captures): one binary.
file(GLOB_RECURSE NIGHTSKY_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(nightsky_unit_tests ${NIGHTSKY_UNIT_TESTS})
target_link_libraries(nightsky_unit_tests PRIVATE nightsky::daemon nightsky::campaign nightsky::joint nightsky::report nightsky::sim nightsky_warnings GTest::gtest_main GTest::gmock)
target_include_directories(nightsky_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(nightsky_unit_tests PRIVATE
  NIGHTSKY_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  NIGHTSKY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(nightsky_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The headers (nearly) every test parses, precompiled once per test binary: a test file's own
# includes still say what it uses, this only saves the compiler re-reading them (what it saves
# per test file: docs/performance.md, build times).
option(NIGHTSKY_TEST_PCH "Precompile the test binaries' common headers" ON)
set(NIGHTSKY_TEST_PCH_HEADERS <gtest/gtest.h> <nlohmann/json.hpp> <Eigen/Core> <Eigen/Geometry>
    <filesystem> <fstream> <optional> <sstream> <string> <vector>)
# GCC 12 loses the system-header mark of libstdc++'s inlined string code through a precompiled
# header, so its known false positives (-Warray-bounds, -Wstringop-overflow on std::string's
# operator+, GCC bugs 105329 and 105651) would fail the -Werror build of the tests; they are
# turned off for the test binaries only, never for the code the tests test.
set(NIGHTSKY_TEST_PCH_OPTIONS $<$<CXX_COMPILER_ID:GNU>:-Wno-array-bounds -Wno-stringop-overflow -Wno-restrict>)
if(NIGHTSKY_TEST_PCH)
  target_precompile_headers(nightsky_unit_tests PRIVATE ${NIGHTSKY_TEST_PCH_HEADERS})
  target_compile_options(nightsky_unit_tests PRIVATE ${NIGHTSKY_TEST_PCH_OPTIONS})
endif()

# Tier 4: the real binaries, over pseudo-terminals and sockets.
file(GLOB_RECURSE NIGHTSKY_E2E_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/*.cpp)
if(NIGHTSKY_E2E_TESTS)
  add_executable(nightsky_e2e_tests ${NIGHTSKY_E2E_TESTS})
  target_link_libraries(nightsky_e2e_tests PRIVATE nightsky::daemon nightsky::report nightsky::sim nightsky_warnings GTest::gtest_main)
  target_include_directories(nightsky_e2e_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(nightsky_e2e_tests PRIVATE
    NIGHTSKY_BIN_DIR="${PROJECT_BINARY_DIR}"
    NIGHTSKY_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    NIGHTSKY_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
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
  if(NIGHTSKY_TEST_PCH)
    target_precompile_headers(nightsky_e2e_tests PRIVATE ${NIGHTSKY_TEST_PCH_HEADERS})
    target_compile_options(nightsky_e2e_tests PRIVATE ${NIGHTSKY_TEST_PCH_OPTIONS})
  endif()
endif()

# The build enforces the layers (docs/architecture.md).
add_subdirectory(layering)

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
