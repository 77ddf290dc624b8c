antisway_module(antisway_daemon_core ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp RECURSE EXCLUDE "/daemon/main\\.cpp$"
  LAYER daemon DEPS antisway_control antisway_drivers antisway_common yaml-cpp spdlog::spdlog)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  # The production daemon: SocketCAN only; the simulated run is tools/antiswayd_sim.
  add_executable(antiswayd main.cpp)
  target_link_libraries(antiswayd PRIVATE antisway_daemon_core CLI11::CLI11 antisway_warnings)
  target_compile_definitions(antiswayd PRIVATE ANTISWAY_VERSION="${PROJECT_VERSION}")
endif()
