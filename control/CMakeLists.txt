file(GLOB ANTISWAY_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(antisway_control STATIC ${ANTISWAY_CONTROL_SOURCES})
target_include_directories(antisway_control PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(antisway_control PUBLIC Eigen3::Eigen PkgConfig::IPOPT PRIVATE antisway_warnings)
