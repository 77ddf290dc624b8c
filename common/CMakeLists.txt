# What the daemon and the tools share below the daemon: the strict YAML section reader with its
# file:line:column errors (config/), and the real-time primitives of the 1 kHz loop (rt/; Boost's
# header-only lock-free queue from /usr/include).
antisway_module(antisway_common ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp RECURSE LAYER common DEPS yaml-cpp)
