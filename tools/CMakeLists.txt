antisway_module(antisway_sim ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp LAYER tools
  DEPS antisway_control antisway_common yaml-cpp)
antisway_module(antisway_scenario ${CMAKE_CURRENT_SOURCE_DIR}/scenario/*.cpp EXCLUDE ".*/main\\.cpp$"
  LAYER tools DEPS antisway_sim antisway_daemon_core nlohmann_json::nlohmann_json)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/scenario/main.cpp)
  add_executable(crane-scenario scenario/main.cpp)
  target_link_libraries(crane-scenario PRIVATE antisway_scenario CLI11::CLI11 antisway_warnings)
  target_compile_definitions(crane-scenario PRIVATE ANTISWAY_TOOLS_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
    ANTISWAY_VERSION="${PROJECT_VERSION}")
endif()

# The simulated crane on a CAN bus (issue 3) lives in tools/crane_sim/.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/crane_sim/CMakeLists.txt)
  add_subdirectory(crane_sim)
endif()

# antiswayd-sim: the daemon's code on the in-process bus with crane-sim as the plant.
# antiswayctl and antiswayd-sim land in build/<preset>/tools/ beside crane-scenario (their CMake
# directories are *.dir, so that build/release/tools/antiswayctl is the program, not a folder).
# A build tree from before that has folders where the programs go now: remove them.
foreach(_old antiswayctl antiswayd_sim)
  if(IS_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/${_old})
    file(REMOVE_RECURSE ${CMAKE_CURRENT_BINARY_DIR}/${_old})
  endif()
endforeach()
add_subdirectory(antiswayd_sim antiswayd_sim.dir)

# antiswayctl: the daemon's command-line client (status, trace, fault-reset over its Unix socket).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/antiswayctl/CMakeLists.txt)
  add_subdirectory(antiswayctl antiswayctl.dir)
endif()

# Performance tools of the report (tools/perf/report.sh): solve distribution, scaling, robustness sweep.
add_subdirectory(perf)
