file(GLOB ANTISWAY_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp)
add_library(antisway_sim STATIC ${ANTISWAY_SIM_SOURCES})
target_include_directories(antisway_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(antisway_sim PUBLIC antisway_control PRIVATE antisway_warnings)

file(GLOB ANTISWAY_SCENARIO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scenario/*.cpp)
list(FILTER ANTISWAY_SCENARIO_SOURCES EXCLUDE REGEX ".*/main\\.cpp$")
if(ANTISWAY_SCENARIO_SOURCES)
  add_library(antisway_scenario STATIC ${ANTISWAY_SCENARIO_SOURCES})
  target_include_directories(antisway_scenario PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(antisway_scenario PUBLIC antisway_sim antisway_daemon_core PRIVATE antisway_warnings)
  add_executable(crane-scenario scenario/main.cpp)
  target_link_libraries(crane-scenario PRIVATE antisway_scenario antisway_warnings)
endif()

# The simulated crane on a CAN bus (issue 3) lives in tools/crane_sim/.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/crane_sim/CMakeLists.txt)
  add_subdirectory(crane_sim)
endif()
