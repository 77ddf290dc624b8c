antisway_module(antisway_control ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp LAYER control DEPS Eigen3::Eigen PkgConfig::IPOPT)
