# libFuzzer targets (NIGHTSKY_FUZZ=ON, clang only). The main library is built without fuzzer
# instrumentation, so the fuzzed sources are compiled straight into each fuzzer.
#   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
#         -DNIGHTSKY_FUZZ=ON -DNIGHTSKY_BUILD_TESTS=OFF
#   cmake --build build-fuzz --target fuzz_capture
#   build-fuzz/tests/fuzz/fuzz_capture -max_total_time=60 tests/fuzz/corpus
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "NIGHTSKY_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(NIGHTSKY_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer
                        -fno-sanitize-recover=undefined)

file(GLOB NIGHTSKY_FUZZ_LIB_SOURCES CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/src/lib/protocol/*.cpp
  ${PROJECT_SOURCE_DIR}/src/lib/capture/*.cpp
  ${PROJECT_SOURCE_DIR}/src/lib/core/*.cpp)

add_executable(fuzz_capture fuzz_capture.cpp ${NIGHTSKY_FUZZ_LIB_SOURCES})
target_include_directories(fuzz_capture PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_compile_definitions(fuzz_capture PRIVATE NIGHTSKY_VERSION="${PROJECT_VERSION}"
  NIGHTSKY_LAYER_CORE=1 NIGHTSKY_LAYER_PROTOCOL=1 NIGHTSKY_LAYER_CAPTURE=1)
target_compile_options(fuzz_capture PRIVATE ${NIGHTSKY_FUZZ_FLAGS})
target_link_options(fuzz_capture PRIVATE ${NIGHTSKY_FUZZ_FLAGS})
target_link_libraries(fuzz_capture PRIVATE
  nightsky_warnings Eigen3::Eigen nlohmann_json::nlohmann_json spdlog::spdlog PkgConfig::ERFA
  PkgConfig::ZSTD)

# The bounded run the test suite makes (tools/run-tests.sh): 60 s from the seed corpus, copied to a
# scratch directory so that new inputs never land in the source tree.
add_test(NAME fuzz_capture_bounded
  COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
          sh -c "rm -rf corpus-run && cp -r ${CMAKE_CURRENT_SOURCE_DIR}/corpus corpus-run && $<TARGET_FILE:fuzz_capture> -max_total_time=60 -print_final_stats=1 corpus-run"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(fuzz_capture_bounded PROPERTIES TIMEOUT 300)
