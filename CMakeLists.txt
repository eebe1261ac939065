cmake_minimum_required(VERSION 3.25)
project(nightsky VERSION 0.1.0 LANGUAGES C CXX)

# Options (all prefixed NIGHTSKY_).
option(NIGHTSKY_BUILD_TESTS "Build the test suite" ON)
option(NIGHTSKY_BUILD_BENCHMARKS "Build the benchmark programs" ON)
option(NIGHTSKY_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(NIGHTSKY_WERROR "Treat warnings as errors" OFF)
option(NIGHTSKY_FUZZ "Build the libFuzzer targets (needs clang)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(ERFA REQUIRED IMPORTED_TARGET erfa)
pkg_check_modules(SERIALPORT REQUIRED IMPORTED_TARGET libserialport)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
pkg_check_modules(SYSTEMD IMPORTED_TARGET libsystemd)

# Warnings for every target of ours; no global fast-math (the error budget is in milli-arcseconds).
add_library(nightsky_warnings INTERFACE)
target_compile_options(nightsky_warnings INTERFACE -Wall -Wextra -Wshadow -Wconversion -Wpedantic)
if(NIGHTSKY_WERROR)
  target_compile_options(nightsky_warnings INTERFACE -Werror)
endif()
if(NIGHTSKY_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# The core library: all logic lives here; programs are thin mains.
file(GLOB_RECURSE NIGHTSKY_CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/lib/*.cpp)
add_library(nightsky_core STATIC ${NIGHTSKY_CORE_SOURCES})
target_include_directories(nightsky_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(nightsky_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json spdlog::spdlog
  PRIVATE nightsky_warnings PkgConfig::ERFA PkgConfig::SERIALPORT PkgConfig::TOMLPP Threads::Threads)
target_compile_definitions(nightsky_core PUBLIC NIGHTSKY_VERSION="${PROJECT_VERSION}")
set_target_properties(nightsky_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

function(nightsky_program name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE nightsky_core nightsky_warnings CLI11::CLI11)
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

foreach(prog nightsky-replay nightsky-sim nightskyd nightskyctl nightsky-report)
  if(EXISTS ${PROJECT_SOURCE_DIR}/src/${prog}/main.cpp)
    nightsky_program(${prog} src/${prog}/main.cpp)
  endif()
endforeach()

install(FILES config/nightsky.toml config/chrony.conf.example config/gpsd.example
              systemd/99-nightsky.rules
        DESTINATION ${CMAKE_INSTALL_DATADIR}/nightsky/examples)
install(FILES systemd/nightsky@.service DESTINATION lib/systemd/system)
install(FILES systemd/nightsky.sysusers DESTINATION lib/sysusers.d RENAME nightsky.conf)
install(FILES README.md docs/clock.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

if(NIGHTSKY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(NIGHTSKY_BUILD_BENCHMARKS AND EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(NIGHTSKY_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
