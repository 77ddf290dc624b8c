# Extra build types: Asan (AddressSanitizer + UndefinedBehaviorSanitizer) and Tsan (ThreadSanitizer).
set(_san_common "-O1 -g -fno-omit-frame-pointer")
set(CMAKE_CXX_FLAGS_ASAN "${_san_common} -fsanitize=address,undefined -fno-sanitize-recover=undefined"
    CACHE STRING "C++ flags for the Asan build type" FORCE)
set(CMAKE_EXE_LINKER_FLAGS_ASAN "-fsanitize=address,undefined" CACHE STRING "" FORCE)
set(CMAKE_SHARED_LINKER_FLAGS_ASAN "-fsanitize=address,undefined" CACHE STRING "" FORCE)
set(CMAKE_CXX_FLAGS_TSAN "${_san_common} -fsanitize=thread" CACHE STRING "C++ flags for the Tsan build type" FORCE)
set(CMAKE_EXE_LINKER_FLAGS_TSAN "-fsanitize=thread" CACHE STRING "" FORCE)
set(CMAKE_SHARED_LINKER_FLAGS_TSAN "-fsanitize=thread" CACHE STRING "" FORCE)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# The layers, lowest first, and what each may include of ours (the rest of the tree is not on its
# include path, so a lower layer including a higher one does not compile; test_layers checks it):
#   control  (the pure control core)     nothing of ours
#   drivers  (CAN, CANopen, devices)     nothing of ours
#   common   (YAML reader, RT primitives) nothing of ours
#   daemon   (antiswayd's library)       control, drivers, common
#   tools    (simulators, runners, CLIs) control, drivers, common, daemon
# Each layer's include root is a directory in the build tree holding one link, <layer> -> the
# source folder, so `#include "daemon/..."` resolves only for targets that link the daemon.
function(antisway_layer_root layer out)
  set(root ${PROJECT_BINARY_DIR}/layers/${layer})
  if(NOT IS_SYMLINK ${root}/${layer})
    file(MAKE_DIRECTORY ${root})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${layer} ${root}/${layer} SYMBOLIC)
  endif()
  set(${out} ${root} PARENT_SCOPE)
endfunction()

# antisway_module(<target> <glob> LAYER <layer> [RECURSE] [EXCLUDE <regex>] [DEPS <targets...>])
# A static library of the sources matching the glob, or an interface target while it has none.
function(antisway_module target pattern)
  cmake_parse_arguments(M "RECURSE" "EXCLUDE;LAYER" "DEPS" ${ARGN})
  if(NOT M_LAYER)
    message(FATAL_ERROR "antisway_module(${target}): LAYER missing")
  endif()
  antisway_layer_root(${M_LAYER} _root)
  if(M_RECURSE)
    file(GLOB_RECURSE _src CONFIGURE_DEPENDS ${pattern})
  else()
    file(GLOB _src CONFIGURE_DEPENDS ${pattern})
  endif()
  if(M_EXCLUDE)
    list(FILTER _src EXCLUDE REGEX "${M_EXCLUDE}")
  endif()
  if(_src)
    add_library(${target} STATIC ${_src})
    target_include_directories(${target} PUBLIC ${_root})
    target_link_libraries(${target} PUBLIC ${M_DEPS} PRIVATE antisway_warnings)
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE ${_root})
    target_link_libraries(${target} INTERFACE ${M_DEPS})
  endif()
endfunction()
