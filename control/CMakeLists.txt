antisway_module(antisway_control ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp DEPS Eigen3::Eigen PkgConfig::IPOPT)
