cmake_minimum_required(VERSION 3.25)
project(antisway VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(ANTISWAY_WERROR "Treat warnings as errors" ON)
option(ANTISWAY_BUILD_TESTS "Build tests and benchmarks" ON)
option(ANTISWAY_FUZZ "Build the libFuzzer targets (clang only)" OFF)

include(cmake/BuildTypes.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
# JSON off the real-time path: the status, loop_stats.json, crane-scenario's metrics.json.
find_package(nlohmann_json CONFIG REQUIRED)

add_library(antisway_warnings INTERFACE)
# -Wno-restrict: GCC 12 reports false -Wrestrict on std::string concatenation at -O3 (GCC PR 105329).
# -Wno-maybe-uninitialized: GCC 12 at -O1 with sanitizers warns falsely inside std::regex.
target_compile_options(antisway_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<CONFIG:Asan,Tsan>>:-Wno-maybe-uninitialized>
  $<$<BOOL:${ANTISWAY_WERROR}>:-Werror>)

# Each folder is one library; sources are picked up by glob so that modules can be
# added without touching this file (CONFIGURE_DEPENDS re-globs on every build).
add_subdirectory(control)
add_subdirectory(drivers)
add_subdirectory(common)
add_subdirectory(daemon)
add_subdirectory(tools)

include(cmake/Install.cmake)

if(ANTISWAY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
