# libFuzzer targets (NIGHTSKY_FUZZ=ON, clang only). The main library is built without fuzzer
# instrumentation, so the fuzzed sources are compiled once more, instrumented, into one library
# that every fuzzer links.
#   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
#         -DNIGHTSKY_FUZZ=ON -DNIGHTSKY_BUILD_TESTS=OFF
#   cmake --build build-fuzz --target fuzz_capture
#   build-fuzz/tests/fuzz/fuzz_capture -max_total_time=60 tests/fuzz/corpus
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "NIGHTSKY_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(NIGHTSKY_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer
                        -fno-sanitize-recover=undefined)

# The stats document, the control request parser and the configuration loader. Their sources
# (every module from core to config, and the control protocol) are built once, instrumented,
# into one library the fuzzers link (-fsanitize=fuzzer-no-link: no main of its own).
#   cmake --build build-fuzz --target fuzz_stats fuzz_control fuzz_config
#   build-fuzz/tests/fuzz/fuzz_stats -max_total_time=600 tests/fuzz/corpus_stats
file(GLOB NIGHTSKY_FUZZ_DOC_SOURCES CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/src/lib/core/*.cpp
  ${PROJECT_SOURCE_DIR}/src/lib/stats/*.cpp
  ${PROJECT_SOURCE_DIR}/src/lib/earth/*.cpp
  ${PROJECT_SOURCE_DIR}/src/lib/estimator/*.cpp
  ${PROJECT_SOURCE_DIR}/src/lib/protocol/*.cpp
  ${PROJECT_SOURCE_DIR}/src/lib/capture/*.cpp
  ${PROJECT_SOURCE_DIR}/src/lib/pipeline/*.cpp
  ${PROJECT_SOURCE_DIR}/src/lib/acquisition/*.cpp
  ${PROJECT_SOURCE_DIR}/src/lib/config/*.cpp)
add_library(nightsky_fuzz_docs STATIC ${NIGHTSKY_FUZZ_DOC_SOURCES}
            ${PROJECT_SOURCE_DIR}/src/lib/control/control_protocol.cpp
            ${PROJECT_SOURCE_DIR}/src/lib/control/stats_text.cpp)
target_include_directories(nightsky_fuzz_docs PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_compile_definitions(nightsky_fuzz_docs PUBLIC NIGHTSKY_VERSION="${PROJECT_VERSION}"
  NIGHTSKY_LAYER_CORE=1 NIGHTSKY_LAYER_STATS=1 NIGHTSKY_LAYER_EARTH=1 NIGHTSKY_LAYER_ESTIMATOR=1
  NIGHTSKY_LAYER_PROTOCOL=1 NIGHTSKY_LAYER_CAPTURE=1 NIGHTSKY_LAYER_PIPELINE=1
  NIGHTSKY_LAYER_CONFIG=1 NIGHTSKY_LAYER_CONTROL=1 NIGHTSKY_LAYER_ACQUISITION=1)
target_compile_options(nightsky_fuzz_docs PRIVATE -fsanitize=fuzzer-no-link,address,undefined
                       -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
target_link_libraries(nightsky_fuzz_docs PRIVATE nightsky_warnings PUBLIC Eigen3::Eigen
  nlohmann_json::nlohmann_json PkgConfig::ERFA PkgConfig::ZSTD PkgConfig::TOMLPP)

# The capture fuzzer links the same instrumented library (it uses core, protocol and capture of it).
add_executable(fuzz_capture fuzz_capture.cpp)
target_compile_options(fuzz_capture PRIVATE ${NIGHTSKY_FUZZ_FLAGS})
target_link_options(fuzz_capture PRIVATE ${NIGHTSKY_FUZZ_FLAGS})
target_link_libraries(fuzz_capture PRIVATE nightsky_fuzz_docs nightsky_warnings spdlog::spdlog)

# The bounded run the test suite makes (tools/run-tests.sh): 60 s from the seed corpus, copied to a
# scratch directory so that new inputs never land in the source tree.
add_test(NAME fuzz_capture_bounded
  COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
          sh -c "rm -rf corpus-run && cp -r ${CMAKE_CURRENT_SOURCE_DIR}/corpus corpus-run && $<TARGET_FILE:fuzz_capture> -max_total_time=60 -print_final_stats=1 corpus-run"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(fuzz_capture_bounded PROPERTIES TIMEOUT 300)

# The bounded runs of the test suite: 20 s each from its seed corpus (with the capture
# target's 60 s, two minutes of fuzzing in tools/run-tests.sh), in a scratch copy.
foreach(target stats control config)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_compile_options(fuzz_${target} PRIVATE ${NIGHTSKY_FUZZ_FLAGS})
  target_link_options(fuzz_${target} PRIVATE ${NIGHTSKY_FUZZ_FLAGS})
  target_link_libraries(fuzz_${target} PRIVATE nightsky_fuzz_docs nightsky_warnings)
  add_test(NAME fuzz_${target}_bounded
    COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1
            sh -c "rm -rf corpus-${target}-run && cp -r ${CMAKE_CURRENT_SOURCE_DIR}/corpus_${target} corpus-${target}-run && $<TARGET_FILE:fuzz_${target}> -max_total_time=20 -print_final_stats=1 corpus-${target}-run"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(fuzz_${target}_bounded PROPERTIES TIMEOUT 120)
endforeach()
