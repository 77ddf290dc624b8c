// The CiA 402 device control commands (IEC 61800-7-201 table "device control commands") that the
// travel and the hoist drives share: each transition written out from the standard's table.

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "tools/crane_sim/cia402_transitions.hpp"

namespace antisway::crane_sim {
namespace {

using S = drivers::cia402::State;

std::vector<S> path(S from, std::uint16_t cw, std::int64_t quick_stop_option = 2) {
  const Cia402Transitions t = cia402_transitions(from, cw, quick_stop_option);
  return std::vector<S>(t.to.begin(), t.to.begin() + t.count);
}

TEST(Cia402Transitions, EachCommandOfTheTable) {
  // Shutdown 0110, switch on 0111, enable operation 1111, disable voltage xx0x, quick stop x01x.
  EXPECT_EQ(path(S::kSwitchOnDisabled, 0x06), (std::vector<S>{S::kReadyToSwitchOn}));  // 2
  EXPECT_EQ(path(S::kSwitchOnDisabled, 0x0F), (std::vector<S>{}));
  EXPECT_EQ(path(S::kReadyToSwitchOn, 0x07), (std::vector<S>{S::kSwitchedOn}));  // 3
  EXPECT_EQ(path(S::kReadyToSwitchOn, 0x0F),
            (std::vector<S>{S::kSwitchedOn, S::kOperationEnabled}));                   // 3 + 4
  EXPECT_EQ(path(S::kReadyToSwitchOn, 0x00), (std::vector<S>{S::kSwitchOnDisabled}));  // 7
  EXPECT_EQ(path(S::kReadyToSwitchOn, 0x02), (std::vector<S>{S::kSwitchOnDisabled}));  // 7
  EXPECT_EQ(path(S::kReadyToSwitchOn, 0x06), (std::vector<S>{}));
  EXPECT_EQ(path(S::kSwitchedOn, 0x0F), (std::vector<S>{S::kOperationEnabled}));  // 4
  EXPECT_EQ(path(S::kSwitchedOn, 0x06), (std::vector<S>{S::kReadyToSwitchOn}));   // 6
  EXPECT_EQ(path(S::kSwitchedOn, 0x0B), (std::vector<S>{S::kSwitchOnDisabled}));  // 10
  EXPECT_EQ(path(S::kSwitchedOn, 0x07), (std::vector<S>{}));
  EXPECT_EQ(path(S::kOperationEnabled, 0x07), (std::vector<S>{S::kSwitchedOn}));        // 5
  EXPECT_EQ(path(S::kOperationEnabled, 0x06), (std::vector<S>{S::kReadyToSwitchOn}));   // 8
  EXPECT_EQ(path(S::kOperationEnabled, 0x0D), (std::vector<S>{S::kSwitchOnDisabled}));  // 9
  EXPECT_EQ(path(S::kOperationEnabled, 0x0B), (std::vector<S>{S::kQuickStopActive}));   // 11
  EXPECT_EQ(path(S::kOperationEnabled, 0x0B, 0), (std::vector<S>{S::kSwitchOnDisabled}));
  EXPECT_EQ(path(S::kOperationEnabled, 0x0F), (std::vector<S>{}));
  EXPECT_EQ(path(S::kQuickStopActive, 0x00), (std::vector<S>{S::kSwitchOnDisabled}));     // 12
  EXPECT_EQ(path(S::kQuickStopActive, 0x0F, 6), (std::vector<S>{S::kOperationEnabled}));  // 16
  EXPECT_EQ(path(S::kQuickStopActive, 0x0F, 2), (std::vector<S>{}));
  EXPECT_EQ(path(S::kFault, 0x0F), (std::vector<S>{})) << "the caller handles Fault";
}

}  // namespace
}  // namespace antisway::crane_sim
