# Benchmark programs: they measure speed and memory and print figures for docs/performance.md.
# They are not tests (nothing here is run by ctest). Not part of the default build (the README's
# test command does not wait for them): `cmake --build build --target nightsky-benchmarks` builds
# them all, `--target nightsky-bench-stats` one; `./tools/run-tests.sh --all` (CI) builds them and
# starts each once (--help), so that they keep building and linking.
add_custom_target(nightsky-benchmarks)
function(nightsky_benchmark name source)
  add_executable(${name} EXCLUDE_FROM_ALL ${source})
  add_dependencies(nightsky-benchmarks ${name})
endfunction()
nightsky_benchmark(nightsky-bench bench_nightsky.cpp)
target_link_libraries(nightsky-bench PRIVATE nightsky::config nightsky::sim nightsky_warnings CLI11::CLI11)
target_compile_definitions(nightsky-bench PRIVATE NIGHTSKY_BIN_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(nightsky-bench nightsky-replay)

# nightskyd under socket load, against the pty simulator (needs nightskyd and nightsky-sim built).
nightsky_benchmark(nightsky-bench-daemon-load bench_daemon_load.cpp)
target_link_libraries(nightsky-bench-daemon-load PRIVATE nightsky::daemon nightsky::sim nightsky_warnings CLI11::CLI11 Threads::Threads)
target_include_directories(nightsky-bench-daemon-load PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(nightsky-bench-daemon-load PRIVATE NIGHTSKY_BIN_DIR="${PROJECT_BINARY_DIR}")

# The stats document's cost on the event loop, on a long night with marks.
nightsky_benchmark(nightsky-bench-stats bench_stats_document.cpp)
target_link_libraries(nightsky-bench-stats PRIVATE nightsky::daemon nightsky_warnings CLI11::CLI11)
# A campaign of 8 compressed 12 h nights on every core (replay_campaign).
nightsky_benchmark(nightsky-bench-campaign bench_campaign.cpp)
target_link_libraries(nightsky-bench-campaign PRIVATE nightsky::campaign nightsky::sim nightsky_warnings CLI11::CLI11)
# The dusk rule's cost per sample in nightskyd (NightSplitter, the Sun on its 60 s grid).
nightsky_benchmark(nightsky-bench-dusk bench_dusk.cpp)
target_link_libraries(nightsky-bench-dusk PRIVATE nightsky::daemon nightsky_warnings CLI11::CLI11)
# nightsky-replay --joint over several trackers of one mount (throughput and peak RSS).
nightsky_benchmark(nightsky-bench-joint bench_joint.cpp)
target_link_libraries(nightsky-bench-joint PRIVATE nightsky::sim nightsky_warnings CLI11::CLI11)
target_compile_definitions(nightsky-bench-joint PRIVATE NIGHTSKY_BIN_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(nightsky-bench-joint nightsky-replay)
