antisway_module(antisway_daemon_core ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp RECURSE EXCLUDE "/daemon/main\\.cpp$"
  DEPS antisway_control antisway_drivers yaml-cpp spdlog::spdlog)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  add_executable(antiswayd main.cpp)
  target_link_libraries(antiswayd PRIVATE antisway_daemon_core antisway_warnings)
endif()
