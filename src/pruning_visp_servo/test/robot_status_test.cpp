// ur_dashboard_msgs/SafetyMode values (robot_status.h).
#include <gtest/gtest.h>

#include "pruning_visp_servo/robot_status.h"

namespace pruning_visp_servo {
namespace {

TEST(SafetyModeTest, OnlyNormalAndReducedLetTheArmMove) {
  EXPECT_TRUE(SafetyModeAllowsMotion(1));
  EXPECT_TRUE(SafetyModeAllowsMotion(2));
  for (int mode : {0, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 200}) {
    EXPECT_FALSE(SafetyModeAllowsMotion(static_cast<uint8_t>(mode))) << mode;
  }
  EXPECT_EQ(SafetyModeName(3), "PROTECTIVE_STOP");
  EXPECT_EQ(SafetyModeName(13), "SYSTEM_THREE_POSITION_ENABLING_STOP");
  EXPECT_EQ(SafetyModeName(42), "unknown safety mode 42");
}

}  // namespace
}  // namespace pruning_visp_servo
