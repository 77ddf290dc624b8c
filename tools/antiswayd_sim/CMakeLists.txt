# antiswayd-sim: the daemon's own code (daemon/app/daemon_run) on the in-process bus with crane-sim
# as the plant, in real time; a development tool, not installed.
add_executable(antiswayd-sim main.cpp)
target_link_libraries(antiswayd-sim PRIVATE antisway_daemon_core antisway_crane_sim antisway_scenario
  antisway_warnings)
target_compile_definitions(antiswayd-sim PRIVATE ANTISWAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(antiswayd-sim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
