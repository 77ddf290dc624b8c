find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)

add_library(antisway_all INTERFACE)
target_link_libraries(antisway_all INTERFACE antisway_control antisway_sim antisway_drivers antisway_common
  antisway_daemon_core)
# Tests see the whole tree (tests/common/ and every layer); the layers themselves do not.
target_include_directories(antisway_all INTERFACE ${PROJECT_SOURCE_DIR})
if(TARGET antisway_scenario)
  target_link_libraries(antisway_all INTERFACE antisway_scenario)
endif()
if(TARGET antisway_crane_sim)
  target_link_libraries(antisway_all INTERFACE antisway_crane_sim)
endif()

# One executable per test file: tests/<level>/test_<name>.cpp, labelled by its level.
foreach(level unit integration scenario)
  file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${level}/test_*.cpp)
  foreach(src ${_tests})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE antisway_all GTest::gtest GTest::gmock GTest::gtest_main antisway_warnings)
    target_compile_definitions(${name} PRIVATE ANTISWAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      ANTISWAY_BINARY_DIR="${PROJECT_BINARY_DIR}")
    add_test(NAME ${name} COMMAND ${name})
    set(_labels ${level})
    # Tests that run several threads also run under ThreadSanitizer in CI.
    if(name MATCHES "^test_(rt_|inproc_bus|daemon)")
      list(APPEND _labels threads)
      list(APPEND ANTISWAY_THREAD_TESTS ${name})
    endif()
    set_tests_properties(${name} PROPERTIES LABELS "${_labels}" TIMEOUT 900)
  endforeach()
endforeach()

# Compares the daemon's first second with this machine's own wake-up latency: nothing beside it.
if(TEST test_daemon_start_on_time)
  set_tests_properties(test_daemon_start_on_time PROPERTIES RUN_SERIAL TRUE)
endif()

# tools/test_summary.py (the summary at the end of tools/test.sh) against real ctest output.
add_test(NAME test_summary_script COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_summary_script.sh)
set_tests_properties(test_summary_script PROPERTIES LABELS unit)
# tools/suite_readme.py's goals table against verdicts computed by hand.
add_test(NAME test_suite_readme_script COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_suite_readme_script.sh)
set_tests_properties(test_suite_readme_script PROPERTIES LABELS unit)
# tools/plot_scenario.py on hand-written runs: every figure, the marked events, the legend's labels.
add_test(NAME test_plot_scenario_script COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_plot_scenario_script.sh)
set_tests_properties(test_plot_scenario_script PROPERTIES LABELS unit)

# antiswayctl's command line without a daemon: exit statuses, options before and after the command.
if(TARGET antiswayctl)
  add_test(NAME test_antiswayctl_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_antiswayctl_cli.sh
    $<TARGET_FILE:antiswayctl>)
  set_tests_properties(test_antiswayctl_cli PROPERTIES LABELS unit)
endif()

# crane-sim's and crane-scenario's command lines: help, version, every option, usage errors.
if(TARGET crane-sim AND TARGET crane-scenario)
  add_test(NAME test_tool_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_tool_cli.sh
    $<TARGET_FILE:crane-sim> $<TARGET_FILE:crane-scenario> ${PROJECT_SOURCE_DIR})
  set_tests_properties(test_tool_cli PROPERTIES LABELS unit)
endif()

# The production daemon links no simulator and refers to no path of the source tree.
if(TARGET antiswayd)
  add_test(NAME test_daemon_binary COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_daemon_binary.sh
    $<TARGET_FILE:antiswayd> ${PROJECT_SOURCE_DIR} ${CMAKE_BUILD_TYPE})
  set_tests_properties(test_daemon_binary PROPERTIES LABELS unit)
endif()

# What `cmake --install` and the Debian package put on the crane's PC (tests/integration/test_install.sh),
# from the release build (a sanitizer build's binaries carry source paths and are not what ships).
if(TARGET antiswayd AND TARGET antiswayctl AND CMAKE_BUILD_TYPE STREQUAL "Release")
  add_test(NAME test_install COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_install.sh
    ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(test_install PROPERTIES LABELS integration TIMEOUT 600
    RESOURCE_LOCK antisway_build_tree)  # cpack runs the build tool, as test_layers does
endif()

# `cmake --build --preset tsan --target antisway_thread_tests` builds only what CI runs under TSan.
add_custom_target(antisway_thread_tests DEPENDS ${ANTISWAY_THREAD_TESTS})
if(TARGET antiswayd)
  # test_daemon_simulate runs the three (antiswayd for --check-config and its refusal of
  # --simulate, antiswayctl against antiswayd-sim's control socket); CI's TSan stage builds only
  # this target.
  add_dependencies(antisway_thread_tests antiswayd antiswayd-sim antiswayctl)
endif()

# Benchmarks: tests/bench/bench_<name>.cpp, built always, run by tools/run-benchmarks.sh.
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_*.cpp)
foreach(src ${_benches})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE antisway_all benchmark::benchmark benchmark::benchmark_main antisway_warnings)
  target_compile_definitions(${name} PRIVATE ANTISWAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

# A lower layer including a higher one does not compile (cmake/BuildTypes.cmake).
add_subdirectory(layers)

# Tests that need a real CAN interface (vcan0) live in tests/vcan/ and are added there.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/vcan/CMakeLists.txt)
  add_subdirectory(vcan)
endif()

# The perf tools' and vcan-calibrate's command lines (CLI11): --help, --version, usage errors.
if(TARGET perf_scaling AND TARGET vcan-calibrate)
  add_test(NAME test_tool_command_lines
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_tool_command_lines.sh ${PROJECT_VERSION}
      perf_scaling=$<TARGET_FILE:perf_scaling>
      perf_robustness_sweep=$<TARGET_FILE:perf_robustness_sweep>
      perf_solve_distribution=$<TARGET_FILE:perf_solve_distribution>
      vcan-calibrate=$<TARGET_FILE:vcan-calibrate>)
  set_tests_properties(test_tool_command_lines PROPERTIES LABELS unit)
endif()

# libFuzzer targets (clang): cmake --preset fuzz, or tools/fuzz.sh SECONDS.
if(ANTISWAY_FUZZ)
  add_subdirectory(fuzz)
endif()
