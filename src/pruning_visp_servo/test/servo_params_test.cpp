// Parameter validation: the defaults are valid, every bad value names its key.
#include <string>

#include <gtest/gtest.h>

#include "pruning_visp_servo/servo_params.h"

namespace pruning_visp_servo {
namespace {

bool HasErrorFor(const ServoParams& params, const std::string& key) {
  for (const std::string& error : ValidateServoParams(params)) {
    if (error.compare(0, key.size() + 1, key + ":") == 0) return true;
  }
  return false;
}

TEST(ServoParamsTest, DefaultsAreValid) {
  const std::vector<std::string> errors = ValidateServoParams(ServoParams());
  EXPECT_TRUE(errors.empty()) << errors.front();
}

TEST(ServoParamsTest, BadValuesNameTheirKey) {
  ServoParams p;
  p.paper.gain_lateral = -1.0;
  EXPECT_TRUE(HasErrorFor(p, "paper/gain_lateral"));
  const std::vector<std::string> errors = ValidateServoParams(p);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0], "paper/gain_lateral: must be in [1e-09, 0.01], got -1");

  p = ServoParams();
  p.realign_threshold_px = 5.0;
  EXPECT_TRUE(HasErrorFor(p, "realign_threshold_px"));
  p = ServoParams();
  p.stop_depth = 0.1;  // below the sensor's min-Z
  EXPECT_TRUE(HasErrorFor(p, "stop_depth"));
  p = ServoParams();
  p.ik_timeout = 0.5;  // longer than a control period
  EXPECT_TRUE(HasErrorFor(p, "ik/timeout"));
  p = ServoParams();
  p.lost_after_frames = 0;
  EXPECT_TRUE(HasErrorFor(p, "safety/lost_after_frames"));
  p = ServoParams();
  p.control_period = NAN;
  EXPECT_TRUE(HasErrorFor(p, "control_period"));
  p = ServoParams();
  p.ibvs.gain_at_infinity = 5.0;
  EXPECT_TRUE(HasErrorFor(p, "ibvs/gain_at_zero"));
  p = ServoParams();
  p.depth.branch_depth_band = 0.0;
  EXPECT_TRUE(HasErrorFor(p, "depth/branch_depth_band"));
  p = ServoParams();
  p.depth.branch_samples = 0;
  EXPECT_TRUE(HasErrorFor(p, "depth/branch_samples"));
  p = ServoParams();
  p.compensate_branch_radius = true;
  p.depth.max_branch_radius = 0.05;  // compensated stop 0.15 m < min-Z
  EXPECT_TRUE(HasErrorFor(p, "depth/max_branch_radius"));
  p.compensate_branch_radius = false;
  EXPECT_FALSE(HasErrorFor(p, "depth/max_branch_radius"));
}

TEST(ServoParamsTest, NamesParse) {
  IkSolverType solver;
  EXPECT_TRUE(ParseIkSolver("fast", &solver));
  EXPECT_EQ(solver, IkSolverType::kFast);
  EXPECT_FALSE(ParseIkSolver("trac_ik", &solver));
  JacobianType jacobian;
  EXPECT_TRUE(ParseJacobianType("analytic", &jacobian));
  EXPECT_EQ(jacobian, JacobianType::kAnalytic);
  EXPECT_FALSE(ParseJacobianType("numeric", &jacobian));
}

}  // namespace
}  // namespace pruning_visp_servo
