# test_layers: the layer rule of cmake/BuildTypes.cmake, checked by compiling. For each layer's
# library a probe source includes one header of every layer; the probe must compile where the
# rule allows the include and fail with "no such file" where it forbids it. The allowed probes
# show that a forbidden one fails for the rule, not for a broken probe.
set(_lib_control antisway_control)
set(_lib_drivers antisway_drivers)
set(_lib_common antisway_common)
set(_lib_daemon antisway_daemon_core)
set(_header_control control/crane_params.hpp)
set(_header_drivers drivers/can/can_frame.hpp)
set(_header_common common/rt/seqlock.hpp)
set(_header_daemon daemon/core/supervisor.hpp)
set(_header_tools tools/sim/nonlinear_crane.hpp)
set(_header_tests tests/common/scheme_fixtures.hpp)
# What each layer may include of ours (its own folder and the layers below it).
set(_allowed_control control)
set(_allowed_drivers drivers)
set(_allowed_common common)
set(_allowed_daemon control drivers common daemon)

set(_probes)
foreach(from control drivers common daemon)
  foreach(to control drivers common daemon tools tests)
    set(name layer_probe_${from}_includes_${to})
    set(src ${CMAKE_CURRENT_BINARY_DIR}/${name}.cpp)
    file(CONFIGURE OUTPUT ${src} CONTENT "#include \"${_header_${to}}\"\n")
    add_library(${name} OBJECT EXCLUDE_FROM_ALL ${src})
    target_link_libraries(${name} PRIVATE ${_lib_${from}})
    if(to IN_LIST _allowed_${from})
      list(APPEND _probes "${name}=allowed")
    else()
      list(APPEND _probes "${name}=forbidden")
    endif()
  endforeach()
endforeach()

add_test(NAME test_layers COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_layers.sh ${PROJECT_BINARY_DIR} ${_probes})
# It runs the build tool in the build tree, as cpack in test_install does: never both at once.
set_tests_properties(test_layers PROPERTIES LABELS unit TIMEOUT 600 RESOURCE_LOCK antisway_build_tree)
