# System tests on a real SocketCAN interface (vcan0), labelled `vcan`. Run them through the script
# that provides vcan0 (directly, or in a small VM where the kernel has no CAN):
#   tools/with-vcan.sh ctest --test-dir build -L vcan --output-on-failure
# Run any other way they are skipped (exit 77) unless vcan0 is up; under with-vcan.sh a missing
# vcan0 is a failure. They share vcan0, so ctest never runs two of them at once (RESOURCE_LOCK).
#
# Adding a test needs no edit here for the common cases:
#   tests/vcan/test_<name>.cpp  -> executable test_<name> (all libraries + GoogleTest/GMock)
#   tests/vcan/test_<name>.sh   -> run as is
# Anything else (several processes, arguments):  antisway_vcan_test(<name> <command> [args...]);
# a first argument naming a CMake target is replaced by that target's file.

set(ANTISWAY_VCAN_RUNNER ${CMAKE_CURRENT_SOURCE_DIR}/run-vcan-test.sh)

function(antisway_vcan_test name)
  if(ARGC LESS 2)
    message(FATAL_ERROR "antisway_vcan_test(${name}): no command given")
  endif()
  set(command ${ARGN})
  list(GET command 0 program)
  if(TARGET ${program})
    list(REMOVE_AT command 0)
    list(INSERT command 0 $<TARGET_FILE:${program}>)
  endif()
  add_test(NAME ${name} COMMAND ${ANTISWAY_VCAN_RUNNER} ${command})
  set_tests_properties(${name} PROPERTIES LABELS vcan SKIP_RETURN_CODE 77 RESOURCE_LOCK vcan0
    TIMEOUT 600 ENVIRONMENT "ANTISWAY_SOURCE_DIR=${PROJECT_SOURCE_DIR};ANTISWAY_BINARY_DIR=${PROJECT_BINARY_DIR}")
endfunction()

file(GLOB _vcan_cpp_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${_vcan_cpp_tests})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE antisway_all GTest::gtest GTest::gmock GTest::gtest_main
    antisway_warnings)
  target_compile_definitions(${name} PRIVATE ANTISWAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    ANTISWAY_BINARY_DIR="${PROJECT_BINARY_DIR}")
  antisway_vcan_test(${name} ${name})
endforeach()

file(GLOB _vcan_script_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.sh)
foreach(src ${_vcan_script_tests})
  get_filename_component(name ${src} NAME_WE)
  antisway_vcan_test(${name} ${src})
endforeach()

# The calibration run by tools/vcan/run-calibrated.sh before the vcan tests (not a test itself).
add_executable(vcan-calibrate ${CMAKE_CURRENT_SOURCE_DIR}/vcan_calibrate.cpp)
target_link_libraries(vcan-calibrate PRIVATE antisway_all CLI11::CLI11 antisway_warnings)
target_compile_definitions(vcan-calibrate PRIVATE ANTISWAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ANTISWAY_BINARY_DIR="${PROJECT_BINARY_DIR}" ANTISWAY_VERSION="${PROJECT_VERSION}")

# The independent CANopen peer of the test_peer_*.sh tests (node-canopen from the npm registry,
# exact versions in tests/vcan/peer/package-lock.json): installed into this build tree by the
# build, on the host, because the tools/with-vcan.sh VM has no network. Re-run when the lock file
# changes; without npm or without the registry it warns and the peer tests fail naming the cause.
find_program(ANTISWAY_NPM npm)
if(ANTISWAY_NPM)
  set(_peer_src ${CMAKE_CURRENT_SOURCE_DIR}/peer)
  set(_peer_stamp ${CMAKE_CURRENT_BINARY_DIR}/peer/node_modules/.antisway-lock.sha256)
  add_custom_command(OUTPUT ${_peer_stamp}
    COMMAND ${_peer_src}/npm-ci.sh --keep-going ${CMAKE_CURRENT_BINARY_DIR}/peer
    DEPENDS ${_peer_src}/package.json ${_peer_src}/package-lock.json ${_peer_src}/npm-ci.sh
    COMMENT "npm ci: the vcan tests' CANopen peer (tests/vcan/peer)" VERBATIM)
  add_custom_target(vcan-peer-npm ALL DEPENDS ${_peer_stamp})
endif()
