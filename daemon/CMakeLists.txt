# nlohmann-json (found at the top): the status and loop_stats.json (off the RT path);
# libsystemd: sd_notify(3).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
antisway_module(antisway_daemon_core ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp RECURSE EXCLUDE "/daemon/main\\.cpp$"
  LAYER daemon DEPS antisway_control antisway_drivers antisway_common yaml-cpp spdlog::spdlog
  nlohmann_json::nlohmann_json PkgConfig::LIBSYSTEMD)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  # The production daemon: SocketCAN only; the simulated run is tools/antiswayd_sim.
  add_executable(antiswayd main.cpp)
  target_link_libraries(antiswayd PRIVATE antisway_daemon_core CLI11::CLI11 antisway_warnings)
  target_compile_definitions(antiswayd PRIVATE ANTISWAY_VERSION="${PROJECT_VERSION}")
endif()
