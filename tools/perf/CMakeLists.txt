# Performance tools (issue 5): solve-time distribution, cost scaling, robustness sweep.
# Run them all through tools/perf/report.sh.
find_package(Threads REQUIRED)
foreach(tool solve_distribution scaling robustness_sweep)
  if(EXISTS ${CMAKE_CURRENT_LIST_DIR}/${tool}.cpp)
    add_executable(perf_${tool} ${CMAKE_CURRENT_LIST_DIR}/${tool}.cpp)
    target_link_libraries(perf_${tool} PRIVATE antisway_scenario antisway_control Threads::Threads
      CLI11::CLI11 antisway_warnings)
    target_compile_definitions(perf_${tool} PRIVATE ANTISWAY_VERSION="${PROJECT_VERSION}")
  endif()
endforeach()
