# Benchmark programs: they measure speed and memory and print figures for docs/performance.md.
# They are not tests (nothing here is run by ctest).
add_executable(nightsky-bench bench_nightsky.cpp)
target_link_libraries(nightsky-bench PRIVATE nightsky_core nightsky_warnings CLI11::CLI11)
