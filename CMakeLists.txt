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
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

# Warnings for every target of ours; no global fast-math (the error budget is in milli-arcseconds).
add_library(nightsky_warnings INTERFACE)
target_compile_options(nightsky_warnings INTERFACE -Wall -Wextra -Wshadow -Wconversion -Wpedantic)
if(NIGHTSKY_WERROR)
  target_compile_options(nightsky_warnings INTERFACE -Werror)
endif()
# Debian's hardening (what `DEB_BUILD_MAINT_OPTIONS=hardening=+all dpkg-buildflags` gives on
# Debian 12, PIE being the compiler's default there): stack protector, format checks, fortified
# libc calls (they need optimisation, so not in Debug), RELRO and immediate binding. Left out of
# the sanitizer and fuzz builds, whose run-time checks replace them.
option(NIGHTSKY_HARDENING "Build with Debian's hardening flags (stack protector, fortify, relro, now)" ON)
if(NIGHTSKY_HARDENING AND NOT NIGHTSKY_SANITIZE AND NOT NIGHTSKY_FUZZ)
  add_compile_options(-fstack-protector-strong -Wformat -Werror=format-security
                      $<$<NOT:$<CONFIG:Debug>>:-D_FORTIFY_SOURCE=2>)
  add_link_options(LINKER:-z,relro LINKER:-z,now)
endif()
if(NIGHTSKY_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# The module libraries, one per layer (docs/architecture.md). Each links only the modules below
# it, and each defines NIGHTSKY_LAYER_<MODULE> for itself and everything that links it: the
# headers of a module check that macro (include/nightsky/<module>/layer.hpp), so an upward
# include fails to build (tests/layering shows it).
function(nightsky_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPENDS;PRIVATE_DEPENDS" ${ARGN})
  add_library(nightsky_${name} STATIC ${M_SOURCES})
  add_library(nightsky::${name} ALIAS nightsky_${name})
  target_include_directories(nightsky_${name} PUBLIC ${PROJECT_SOURCE_DIR}/include)
  string(TOUPPER ${name} upper)
  target_compile_definitions(nightsky_${name} PUBLIC NIGHTSKY_LAYER_${upper}=1)
  target_link_libraries(nightsky_${name} PUBLIC ${M_DEPENDS} PRIVATE nightsky_warnings ${M_PRIVATE_DEPENDS})
  set_target_properties(nightsky_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  # Position-independent, but never interposed (static libraries): lets the compiler inline and
  # call directly within a module (its share of a replay's instructions: docs/performance.md).
  target_compile_options(nightsky_${name} PRIVATE -fno-semantic-interposition)
endfunction()

set(L ${PROJECT_SOURCE_DIR}/src/lib)
nightsky_module(core
  SOURCES ${L}/core/errno_text.cpp ${L}/core/linalg.cpp ${L}/core/rotation.cpp
          ${L}/core/safe_output.cpp ${L}/core/time.cpp ${L}/core/utf8.cpp
  DEPENDS Eigen3::Eigen)
target_compile_definitions(nightsky_core PUBLIC NIGHTSKY_VERSION="${PROJECT_VERSION}")
# The stats document as C++ values, with its one serialisation (stats/stats_snapshot.hpp): below
# the pipeline that fills it and every reader (control, report, daemon) that renders it.
nightsky_module(stats
  SOURCES ${L}/stats/daemon_status.cpp ${L}/stats/stats_snapshot.cpp
  DEPENDS nightsky::core nlohmann_json::nlohmann_json)
nightsky_module(earth
  SOURCES ${L}/earth/aberration.cpp ${L}/earth/earth_orientation.cpp ${L}/earth/sun_position.cpp
          ${L}/earth/time_scales.cpp
  DEPENDS nightsky::core PRIVATE_DEPENDS PkgConfig::ERFA)
nightsky_module(estimator
  SOURCES ${L}/estimator/allan.cpp ${L}/estimator/estimator.cpp
          ${L}/estimator/error_classes.cpp ${L}/estimator/frame_accumulator.cpp
          ${L}/estimator/mean_of_axes.cpp
          ${L}/estimator/observation.cpp ${L}/estimator/series_stats.cpp
          ${L}/estimator/variance_interval.cpp ${L}/estimator/verdict.cpp
  DEPENDS nightsky::earth)
nightsky_module(protocol
  SOURCES ${L}/protocol/combination.cpp ${L}/protocol/crc16.cpp ${L}/protocol/link_tracker.cpp
          ${L}/protocol/nsp.cpp ${L}/protocol/slip.cpp ${L}/protocol/temperature.cpp
  DEPENDS nightsky::core)
nightsky_module(capture
  SOURCES ${L}/capture/capture_archive.cpp ${L}/capture/capture_event.cpp
          ${L}/capture/capture_reader.cpp ${L}/capture/capture_record.cpp
          ${L}/capture/capture_writer.cpp ${L}/capture/session_capture.cpp
          ${L}/capture/stream_inputs.cpp
  DEPENDS nightsky::core PRIVATE_DEPENDS nlohmann_json::nlohmann_json PkgConfig::ZSTD)
nightsky_module(pipeline
  SOURCES ${L}/pipeline/clock_rule.cpp ${L}/pipeline/mark_log.cpp ${L}/pipeline/pipeline.cpp
          ${L}/pipeline/prometheus_text.cpp ${L}/pipeline/replay.cpp ${L}/pipeline/pipeline_front.cpp
          ${L}/pipeline/reading_probe.cpp ${L}/pipeline/samples_csv.cpp
          ${L}/pipeline/stats_json.cpp
  DEPENDS nightsky::estimator nightsky::protocol nightsky::capture nightsky::stats
          nlohmann_json::nlohmann_json)
# The acquisition daemon's settings ([acquisition], [daemon], [session]) and their ranges: plain
# data below config, so that config reads them (a recorded configuration holds them) without
# linking the daemon, and the daemon runs on them.
nightsky_module(acquisition
  SOURCES ${L}/acquisition/acquisition_config.cpp
  DEPENDS nightsky::earth)
nightsky_module(config
  SOURCES ${L}/config/config.cpp ${L}/config/replay_config.cpp
  DEPENDS nightsky::pipeline nightsky::acquisition PRIVATE_DEPENDS PkgConfig::TOMLPP)
# Campaigns: several nights grouped by session and replayed in parallel (docs/campaign-json.md).
nightsky_module(campaign
  SOURCES ${L}/campaign/campaign_inputs.cpp ${L}/campaign/campaign_json.cpp
          ${L}/campaign/campaign_replay.cpp
  DEPENDS nightsky::config nlohmann_json::nlohmann_json PRIVATE_DEPENDS Threads::Threads)
# Several trackers on one mount: pairing, the N-cornered hat, nightsky-joint/1 (docs/joint-json.md).
nightsky_module(joint
  SOURCES ${L}/joint/epoch_pairing.cpp ${L}/joint/joint_accumulator.cpp ${L}/joint/joint_campaign.cpp
          ${L}/joint/joint_json.cpp ${L}/joint/joint_replay.cpp
  DEPENDS nightsky::config nightsky::campaign nlohmann_json::nlohmann_json)
nightsky_module(report
  SOURCES ${L}/report/campaign_html.cpp ${L}/report/mark_clusters.cpp ${L}/report/report_classes.cpp
          ${L}/report/joint_campaign_html.cpp ${L}/report/joint_html.cpp
          ${L}/report/report_data.cpp ${L}/report/report_figures.cpp
          ${L}/report/report_html.cpp ${L}/report/svg_plot.cpp
  DEPENDS nightsky::pipeline nightsky::joint)
nightsky_module(control
  SOURCES ${L}/control/control_client.cpp ${L}/control/control_protocol.cpp
          ${L}/control/sessions_text.cpp ${L}/control/stats_text.cpp
  DEPENDS nightsky::stats nlohmann_json::nlohmann_json)
nightsky_module(sim
  SOURCES ${L}/sim/capture_generator.cpp ${L}/sim/mount_model.cpp ${L}/sim/pty_sim.cpp ${L}/sim/responder.cpp
          ${L}/sim/sim_options.cpp ${L}/sim/sky_model.cpp
  DEPENDS nightsky::earth nightsky::protocol nightsky::capture CLI11::CLI11
  PRIVATE_DEPENDS nlohmann_json::nlohmann_json)
nightsky_module(daemon
  SOURCES ${L}/daemon/archive_scheduler.cpp
          ${L}/daemon/background_writer.cpp ${L}/daemon/clock_monitor.cpp
          ${L}/daemon/clock_recorder.cpp ${L}/daemon/clock_watch.cpp
          ${L}/daemon/control_server.cpp ${L}/daemon/control_commands.cpp
          ${L}/daemon/daemon.cpp
          ${L}/daemon/daemon_control.cpp ${L}/daemon/device_link.cpp ${L}/daemon/dusk_crossings.cpp
          ${L}/daemon/event_loop.cpp
          ${L}/daemon/night_boundary.cpp
          ${L}/daemon/night_splitter.cpp ${L}/daemon/pps_monitor.cpp ${L}/daemon/probe_link.cpp
          ${L}/daemon/request_engine.cpp ${L}/daemon/sd_notify.cpp ${L}/daemon/serial_port.cpp
          ${L}/daemon/session.cpp ${L}/daemon/session_archiver.cpp ${L}/daemon/session_catalog.cpp
          ${L}/daemon/startup.cpp ${L}/daemon/journal_log.cpp ${L}/daemon/operator_warnings.cpp
          ${L}/daemon/session_opener.cpp ${L}/daemon/worker_thread.cpp
          ${L}/daemon/stats_builder.cpp ${L}/daemon/state_dir_guard.cpp ${L}/daemon/clock_step.cpp
          ${L}/daemon/mark_limiter.cpp ${L}/daemon/sessions_index.cpp ${L}/daemon/stats_publisher.cpp
          ${L}/daemon/reconnect_schedule.cpp
  DEPENDS nightsky::config nightsky::control nightsky::pipeline spdlog::spdlog
  PRIVATE_DEPENDS PkgConfig::SERIALPORT Threads::Threads)

# Programs: thin mains over the modules.
function(nightsky_program name)
  add_executable(${name} src/${name}/main.cpp)
  target_link_libraries(${name} PRIVATE nightsky_warnings CLI11::CLI11 ${ARGN})
  # The daemon (section 8) goes to sbin, as chronyd and gpsd do; the unit names it there.
  if(name STREQUAL "nightskyd")
    install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
  else()
    install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endfunction()
nightsky_program(nightsky-replay nightsky::campaign nightsky::joint nightsky::control)
nightsky_program(nightsky-sim nightsky::sim nightsky::estimator)
nightsky_program(nightskyd nightsky::daemon)
nightsky_program(nightsky-probe nightsky::daemon)
nightsky_program(nightskyctl nightsky::control)
nightsky_program(nightsky-report nightsky::report nightsky::campaign)

install(FILES config/nightsky.toml config/chrony.conf.example config/gpsd.example
              systemd/99-nightsky.rules
        DESTINATION ${CMAKE_INSTALL_DATADIR}/nightsky/examples)
# The Grafana dashboard and the Prometheus alerting rules (docs/monitoring.md).
install(FILES grafana/nightsky.json DESTINATION ${CMAKE_INSTALL_DATADIR}/nightsky/grafana)
install(FILES prometheus/nightsky.rules.yml DESTINATION ${CMAKE_INSTALL_DATADIR}/nightsky/prometheus)
install(FILES README.md docs/clock.md docs/method.md docs/architecture.md docs/report.md
              docs/stats-json-extensions.md docs/capture-format-extensions.md docs/joint-json-extensions.md docs/exit-codes.md
              docs/monitoring.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
# The man pages, the systemd unit and the configuration file, and the Debian package (cpack).
include(cmake/packaging.cmake)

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
