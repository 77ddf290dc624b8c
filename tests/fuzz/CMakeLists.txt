# libFuzzer targets (issue 6): the CANopen frame decoders, the SDO client fed arbitrary server
# answers, the SDO server (drivers/canopen, crane-sim's drive behind it) fed arbitrary requests,
# the daemon's YAML config loader, the control socket's request reader and the scenario readers
# (crane-scenario's and crane-sim's YAML files, issue 12).
# Added by tests/CMakeLists.txt when ANTISWAY_FUZZ=ON; the "fuzz" preset builds the libraries with
# -fsanitize=fuzzer-no-link (coverage without libFuzzer's main) on top of the Asan build type, and
# only these executables link libFuzzer itself. tools/fuzz.sh builds and runs them.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(WARNING "ANTISWAY_FUZZ=ON needs clang (libFuzzer); the fuzz targets are not built")
  return()
endif()

set(_fuzz_deps_fuzz_canopen_frames antisway_drivers)
set(_fuzz_deps_fuzz_sdo_client antisway_drivers)
set(_fuzz_deps_fuzz_sdo_server antisway_drivers antisway_crane_sim)
set(_fuzz_deps_fuzz_config_loader antisway_daemon_core)
set(_fuzz_deps_fuzz_control_request antisway_daemon_core)
set(_fuzz_deps_fuzz_scenario_file antisway_scenario antisway_crane_sim)

set(ANTISWAY_FUZZ_TARGETS fuzz_canopen_frames fuzz_sdo_client fuzz_sdo_server fuzz_config_loader
  fuzz_control_request fuzz_scenario_file)
foreach(name ${ANTISWAY_FUZZ_TARGETS})
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
  target_link_libraries(${name} PRIVATE ${_fuzz_deps_${name}} antisway_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})  # tests/fuzz/fuzz_input.hpp
  target_compile_features(${name} PRIVATE cxx_std_20)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  # Replaying the seed corpus (and the saved crash reproducers) is a cheap regression test; the
  # corpus directories are only read (-runs=0 mutates nothing and writes nothing).
  set(_inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    list(APPEND _inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  endif()
  add_test(NAME ${name}_corpus COMMAND ${name} -runs=0 ${_inputs})
  set_tests_properties(${name}_corpus PROPERTIES LABELS "fuzz" TIMEOUT 300)
endforeach()

# `cmake --build --preset fuzz --target antisway_fuzz_targets` builds only the fuzzers.
add_custom_target(antisway_fuzz_targets DEPENDS ${ANTISWAY_FUZZ_TARGETS})
