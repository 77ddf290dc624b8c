# drivers/can (frames, SocketCAN, in-process bus) -> canopen (NMT, SDO, PDO, ...; the master side
# and the slave side: object dictionary, SDO server, slave node) -> devices (CiA 402/410/401, GPIO).
find_package(PkgConfig REQUIRED)
pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET libgpiod)
antisway_module(antisway_drivers ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp RECURSE LAYER drivers
  DEPS PkgConfig::GPIOD spdlog::spdlog)
