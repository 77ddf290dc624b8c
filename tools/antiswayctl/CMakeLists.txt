# antiswayctl: operator client of antiswayd's control socket (daemon/ctl/).
add_executable(antiswayctl main.cpp)
target_link_libraries(antiswayctl PRIVATE antisway_daemon_core CLI11::CLI11 antisway_warnings)
target_compile_definitions(antiswayctl PRIVATE ANTISWAY_VERSION="${PROJECT_VERSION}")
set_target_properties(antiswayctl PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
