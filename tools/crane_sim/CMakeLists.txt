# The simulated crane on a CAN bus (issue 3): three CANopen devices (CiA 402 drive, CiA 410
# inclinometer, CiA 401 I/O module) around the nonlinear crane, on the drivers' CANopen slave side
# (drivers/canopen: object dictionary, SDO server, slave node). A library for the tests (linked
# into every test by tests/CMakeLists.txt) and the `crane-sim` executable.
antisway_module(antisway_crane_sim ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp EXCLUDE ".*/main\\.cpp$"
  LAYER tools DEPS antisway_sim antisway_drivers antisway_daemon_core yaml-cpp spdlog::spdlog)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
  add_executable(crane-sim main.cpp)
  target_link_libraries(crane-sim PRIVATE antisway_crane_sim CLI11::CLI11 antisway_warnings)
  target_compile_definitions(crane-sim PRIVATE ANTISWAY_VERSION="${PROJECT_VERSION}")
endif()
