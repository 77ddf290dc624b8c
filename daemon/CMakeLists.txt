antisway_module(antisway_daemon_core ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp RECURSE EXCLUDE "/daemon/main\\.cpp$"
  DEPS antisway_control antisway_drivers yaml-cpp spdlog::spdlog)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  add_executable(antiswayd main.cpp)
  # --simulate links the simulated crane and the scenario metrics (tools/ is added after daemon/;
  # targets are resolved by name at generate time).
  target_link_libraries(antiswayd PRIVATE antisway_daemon_core antisway_crane_sim antisway_scenario
    antisway_warnings)
  target_compile_definitions(antiswayd PRIVATE ANTISWAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
