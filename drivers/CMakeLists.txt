antisway_module(antisway_drivers ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
