# The layers are enforced by the build: a library that includes a header of a module it does not
# link fails to compile (include/nightsky/<module>/layer.hpp). Two probe libraries that link only
# nightsky::earth, built on demand by the tests below (never by the default build):
#   - upward: includes an estimator header -> must fail, with the layer guard's message;
#   - downward: includes core and earth headers -> must build (the probe itself is sound).
add_library(nightsky_layering_upward STATIC EXCLUDE_FROM_ALL upward_include.cpp)
target_link_libraries(nightsky_layering_upward PRIVATE nightsky::earth)
add_library(nightsky_layering_downward STATIC EXCLUDE_FROM_ALL downward_include.cpp)
target_link_libraries(nightsky_layering_downward PRIVATE nightsky::earth)

add_test(NAME Layering.UpwardIncludeFailsToBuild
  COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target nightsky_layering_upward)
set_tests_properties(Layering.UpwardIncludeFailsToBuild PROPERTIES
  PASS_REGULAR_EXPRESSION "nightsky/estimator headers are included by a target that does not link nightsky::estimator"
  RESOURCE_LOCK build_tree)
add_test(NAME Layering.DownwardIncludeBuilds
  COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target nightsky_layering_downward)
set_tests_properties(Layering.DownwardIncludeBuilds PROPERTIES RESOURCE_LOCK build_tree)
