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

# Tier 4: the real binaries, over pseudo-terminals and sockets.
file(GLOB_RECURSE NIGHTSKY_E2E_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/*.cpp)
if(NIGHTSKY_E2E_TESTS)
  add_executable(nightsky_e2e_tests ${NIGHTSKY_E2E_TESTS})
  target_link_libraries(nightsky_e2e_tests PRIVATE nightsky::daemon nightsky::report nightsky::sim nightsky_warnings GTest::gtest_main)
  target_include_directories(nightsky_e2e_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(nightsky_e2e_tests PRIVATE
    NIGHTSKY_BIN_DIR="${PROJECT_BINARY_DIR}"
    NIGHTSKY_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    NIGHTSKY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(nightsky_e2e_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)
endif()

# The build enforces the layers (docs/architecture.md).
add_subdirectory(layering)
