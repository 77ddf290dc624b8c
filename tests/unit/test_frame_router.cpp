// route_frame against CiA 301's predefined connection set (7.3.5, table 72): the identifiers are
// written out by hand from the specification, not computed with cob_id.hpp.
#include <gtest/gtest.h>

#include <cstdint>

#include "drivers/canopen/frame_router.hpp"

namespace antisway::drivers::canopen {
namespace {

CanFrame standard(std::uint32_t id, bool rtr = false) {
  CanFrame f;
  f.id = id;
  f.rtr = rtr;
  return f;
}

struct Row {
  std::uint32_t id;
  FrameService service;
  NodeId node;
  unsigned pdo_number;
};

TEST(FrameRouter, PredefinedConnectionSet) {
  const Row rows[] = {
      {0x000, FrameService::kNmt, 0, 0},           {0x080, FrameService::kSync, 0, 0},
      {0x100, FrameService::kTime, 0, 0},          {0x081, FrameService::kEmcy, 1, 0},
      {0x0FF, FrameService::kEmcy, 127, 0},        {0x181, FrameService::kTpdo, 1, 1},
      {0x201, FrameService::kRpdo, 1, 1},          {0x282, FrameService::kTpdo, 2, 2},
      {0x303, FrameService::kRpdo, 3, 2},          {0x3A0, FrameService::kTpdo, 32, 3},
      {0x47F, FrameService::kRpdo, 127, 3},        {0x485, FrameService::kTpdo, 5, 4},
      {0x505, FrameService::kRpdo, 5, 4},          {0x581, FrameService::kSdoResponse, 1, 0},
      {0x5FF, FrameService::kSdoResponse, 127, 0}, {0x601, FrameService::kSdoRequest, 1, 0},
      {0x701, FrameService::kErrorControl, 1, 0},  {0x77F, FrameService::kErrorControl, 127, 0},
  };
  for (const Row& row : rows) {
    const RoutedFrame r = route_frame(standard(row.id));
    EXPECT_EQ(r.service, row.service) << std::hex << row.id << ": " << to_string(r.service);
    EXPECT_EQ(r.node, row.node) << std::hex << row.id;
    EXPECT_EQ(r.pdo_number, row.pdo_number) << std::hex << row.id;
    EXPECT_FALSE(r.remote);
  }
}

// Node id 0 exists only for NMT, SYNC and TIME; 0x001..0x07F and 0x101..0x17F are not defined.
TEST(FrameRouter, IdentifiersOutsideTheSetAreOther) {
  for (std::uint32_t id : {0x001u, 0x07Fu, 0x101u, 0x17Fu, 0x180u, 0x580u, 0x700u, 0x780u}) {
    EXPECT_EQ(route_frame(standard(id)).service, FrameService::kOther) << std::hex << id;
    EXPECT_EQ(route_frame(standard(id)).node, 0) << std::hex << id;
  }
}

// A 29-bit identifier is never a predefined-set service, even when its low bits look like one.
TEST(FrameRouter, ExtendedFramesAreOutsideTheSet) {
  for (std::uint32_t id : {0x701u, 0x081u, 0x181u, 0x1ABCDEF0u}) {
    CanFrame f = standard(id);
    f.extended = true;
    const RoutedFrame r = route_frame(f);
    EXPECT_EQ(r.service, FrameService::kExtended) << std::hex << id;
    EXPECT_EQ(r.node, 0);
  }
}

// RTR keeps its service (0x701 with RTR is CiA 301's node guarding request of node 1; an RTR on
// a TPDO asks for it): the flag goes with it for the drivers, which refuse RTR as process data.
TEST(FrameRouter, RemoteFramesKeepTheirServiceAndSayRemote) {
  const RoutedFrame guard = route_frame(standard(0x701, true));
  EXPECT_EQ(guard.service, FrameService::kErrorControl);
  EXPECT_EQ(guard.node, 1);
  EXPECT_TRUE(guard.remote);
  const RoutedFrame tpdo = route_frame(standard(0x182, true));
  EXPECT_EQ(tpdo.service, FrameService::kTpdo);
  EXPECT_EQ(tpdo.node, 2);
  EXPECT_EQ(tpdo.pdo_number, 1u);
  EXPECT_TRUE(tpdo.remote);
}

}  // namespace
}  // namespace antisway::drivers::canopen
