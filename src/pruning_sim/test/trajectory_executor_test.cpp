// The rules of the simulated UR controller (trajectory_executor.h), one test per rule.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "pruning_sim/trajectory_executor.h"

namespace pruning_sim {
namespace {

std::vector<JointLimit> Limits(double velocity = 3.0, double acceleration = 40.0) {
  std::vector<JointLimit> limits(6);
  for (JointLimit& l : limits) {
    l.max_velocity = velocity;
    l.max_acceleration = acceleration;
  }
  return limits;
}

JointServoParams NoLag() {  // the controller's rules alone: the servo follows at once
  JointServoParams servo;
  servo.lookahead_time = 0.0;
  servo.gain = 2000.0;
  return servo;
}

Eigen::VectorXd All(double value) { return Eigen::VectorXd::Constant(6, value); }

TrajectoryPointCommand Point(double time_from_start, double position) {
  TrajectoryPointCommand p;
  p.time_from_start = time_from_start;
  p.positions = All(position);
  return p;
}

TrajectoryCommand Command(double stamp, std::vector<TrajectoryPointCommand> points) {
  TrajectoryCommand c;
  c.start_time = stamp;
  c.points = std::move(points);
  return c;
}

class ExecutorTest : public ::testing::Test {
 protected:
  ExecutorTest() : executor(Limits(), NoLag()) { executor.Reset(All(0.0)); }
  CommandVerdict Send(const TrajectoryCommand& c, double now) {
    return executor.Receive(c, now, &message);
  }
  TrajectoryExecutor executor;
  std::string message;
};

TEST_F(ExecutorTest, StampZeroStartsOnArrival) {
  executor.AdvanceTo(1.0);
  EXPECT_EQ(Send(Command(0.0, {Point(0.2, 0.2)}), 1.0), CommandVerdict::kAccepted) << message;
  executor.AdvanceTo(1.1);
  EXPECT_NEAR(executor.setpoint()[0], 0.1, 1e-9);  // a line from where it was, halfway
  executor.AdvanceTo(1.3);
  EXPECT_NEAR(executor.setpoint()[0], 0.2, 1e-12);  // then holds the last point
  EXPECT_NEAR(executor.position()[0], 0.2, 1e-6);
}

TEST_F(ExecutorTest, PointsInThePastAreDroppedAndCounted) {
  executor.AdvanceTo(1.0);
  // Stamped with an image 50 ms old: the point due at 1.0 - 0.05 + 0.033 has passed.
  EXPECT_EQ(Send(Command(0.95, {Point(0.033, 0.1), Point(0.066, 0.2)}), 1.0),
            CommandVerdict::kAccepted);
  EXPECT_EQ(executor.counters().points_dropped, 1u);
  EXPECT_NE(message.find("dropped the first 1"), std::string::npos) << message;
  executor.AdvanceTo(1.016);
  EXPECT_NEAR(executor.setpoint()[0], 0.2, 1e-12);  // the remaining point, reached at 1.016
  // Every point passed: the trajectory is dropped whole and the arm keeps what it had.
  EXPECT_EQ(Send(Command(0.5, {Point(0.033, -1.0)}), 1.016), CommandVerdict::kDroppedAll);
  EXPECT_EQ(executor.counters().points_dropped, 2u);
  EXPECT_EQ(executor.counters().trajectories_dropped, 1u);
  executor.AdvanceTo(1.2);
  EXPECT_NEAR(executor.setpoint()[0], 0.2, 1e-12);
}

TEST_F(ExecutorTest, ANewTrajectoryReplacesTheOldAtItsStartTime) {
  EXPECT_EQ(Send(Command(0.0, {Point(1.0, 1.0)}), 0.0), CommandVerdict::kAccepted);
  executor.AdvanceTo(0.2);
  // Starts at 0.4: until then the old line goes on, then from its state at 0.4 to the new point.
  EXPECT_EQ(Send(Command(0.4, {Point(0.2, 0.0)}), 0.2), CommandVerdict::kAccepted);
  executor.AdvanceTo(0.3);
  EXPECT_NEAR(executor.setpoint()[0], 0.3, 1e-9);
  executor.AdvanceTo(0.4);
  EXPECT_NEAR(executor.setpoint()[0], 0.4, 1e-9);
  executor.AdvanceTo(0.5);
  EXPECT_NEAR(executor.setpoint()[0], 0.2, 1e-9);  // halfway from 0.4 to 0.0
  executor.AdvanceTo(0.7);
  EXPECT_NEAR(executor.setpoint()[0], 0.0, 1e-12);
}

TEST_F(ExecutorTest, AnEmptyTrajectoryHoldsWhereTheArmIs) {
  EXPECT_EQ(Send(Command(0.0, {Point(1.0, 1.0)}), 0.0), CommandVerdict::kAccepted);
  executor.AdvanceTo(0.5);
  const double where = executor.position()[0];
  EXPECT_EQ(Send(Command(0.0, {}), 0.5), CommandVerdict::kHold);
  executor.AdvanceTo(1.5);
  EXPECT_NEAR(executor.position()[0], where, 1e-9);
  EXPECT_NEAR(executor.velocity()[0], 0.0, 1e-12);
}

TEST_F(ExecutorTest, SegmentsAreLinesCubicsOrQuinticsByWhatThePointsCarry) {
  // Positions only: a line (constant velocity).
  EXPECT_EQ(Send(Command(0.0, {Point(1.0, 1.0)}), 0.0), CommandVerdict::kAccepted);
  executor.AdvanceTo(0.25);
  EXPECT_NEAR(executor.setpoint()[0], 0.25, 1e-9);
  // Velocities: the cubic through (0.25, 0.25, v 1) and (1.25, 1.0, v 0).
  TrajectoryPointCommand cubic = Point(1.0, 1.0);
  cubic.velocities = All(0.0);
  EXPECT_EQ(Send(Command(0.0, {cubic}), 0.25), CommandVerdict::kAccepted);
  executor.AdvanceTo(0.75);
  const double s = 0.5, dq = 0.75, v0 = 1.0;
  const double c2 = 3 * dq - 2 * v0, c3 = -2 * dq + v0;  // T = 1
  EXPECT_NEAR(executor.setpoint()[0], 0.25 + v0 * s + c2 * s * s + c3 * s * s * s, 1e-9);
  // Accelerations: a quintic from rest to rest is the smooth 10-15-6 profile.
  executor.Reset(All(0.0));
  TrajectoryPointCommand quintic = Point(1.0, 1.0);
  quintic.velocities = All(0.0);
  quintic.accelerations = All(0.0);
  EXPECT_EQ(Send(Command(0.0, {quintic}), executor.time()), CommandVerdict::kAccepted);
  const double t0 = executor.time();
  executor.AdvanceTo(t0 + 0.25);
  const double u = 0.25;
  EXPECT_NEAR(executor.setpoint()[0],
              10 * std::pow(u, 3) - 15 * std::pow(u, 4) + 6 * std::pow(u, 5), 1e-9);
}

TEST_F(ExecutorTest, SpeedScalingRunsTheTrajectoryClockSlower) {
  executor.SetSpeedScaling(0.5);
  EXPECT_EQ(Send(Command(0.0, {Point(0.2, 0.2)}), 0.0), CommandVerdict::kAccepted);
  executor.AdvanceTo(0.2);
  EXPECT_NEAR(executor.setpoint()[0], 0.1, 1e-9);  // half of the way in the point's time
  executor.SetSpeedScaling(0.0);                   // paused: nothing moves
  executor.AdvanceTo(0.5);
  EXPECT_NEAR(executor.setpoint()[0], 0.1, 1e-9);
  executor.SetSpeedScaling(1.0);
  executor.AdvanceTo(0.6);
  EXPECT_NEAR(executor.setpoint()[0], 0.2, 1e-9);
  EXPECT_THROW(executor.SetSpeedScaling(1.5), std::invalid_argument);
  EXPECT_THROW(executor.SetSpeedScaling(-0.1), std::invalid_argument);
}

TEST(ExecutorServoTest, TheJointServoLagsBehindARampByItsTimeConstant) {
  JointServoParams servo;  // the driver's defaults: lookahead 0.03 s, gain 2000
  TrajectoryExecutor executor(Limits(), servo);
  executor.Reset(All(0.0));
  std::string message;
  executor.Receive(Command(0.0, {Point(2.0, 1.0)}), 0.0, &message);  // 0.5 rad/s ramp
  executor.AdvanceTo(1.0);
  const double lag = executor.setpoint()[0] - executor.position()[0];
  // Steady state: behind by the time constant, less the one tick the setpoint leads by.
  EXPECT_NEAR(lag, 0.5 * (0.03 + 1.0 / 2000.0 - TrajectoryExecutor::kTick), 2e-4);
  EXPECT_NEAR(executor.velocity()[0], 0.5, 1e-3);
  EXPECT_THROW(TrajectoryExecutor(Limits(), JointServoParams{0.5, 2000.0}), std::invalid_argument);
  EXPECT_THROW(TrajectoryExecutor(Limits(), JointServoParams{0.03, 50.0}), std::invalid_argument);
}

TEST(ExecutorLimitsTest, VelocityAccelerationAndPositionLimitsHold) {
  std::vector<JointLimit> limits = Limits(1.0, 3.0);
  limits[2].min_position = -M_PI;
  limits[2].max_position = M_PI;
  TrajectoryExecutor executor(limits, JointServoParams());
  executor.Reset(All(0.0));
  std::string message;
  // A jump far beyond what the arm can do, and the elbow beyond its limit.
  TrajectoryPointCommand p = Point(0.01, 2.0);
  p.positions[2] = 10.0;
  EXPECT_EQ(executor.Receive(Command(0.0, {p}), 0.0, &message), CommandVerdict::kAccepted);
  // Executed up to the limit, and said and counted (docs/controller.md).
  EXPECT_NE(message.find("point 0: elbow_joint at 10 rad is outside its limits"), std::string::npos)
      << message;
  EXPECT_EQ(executor.counters().points_beyond_limits, 1u);
  EXPECT_NE(executor.CheckPositionLimits(p.positions), "");
  EXPECT_EQ(executor.CheckPositionLimits(All(0.5)), "");
  Eigen::VectorXd v_previous = executor.velocity();
  for (int k = 1; k <= 2000; ++k) {
    executor.AdvanceTo(k * TrajectoryExecutor::kTick);
    for (int i = 0; i < 6; ++i) {
      EXPECT_LE(std::abs(executor.velocity()[i]), 1.0 + 1e-12);
      EXPECT_LE(std::abs(executor.velocity()[i] - v_previous[i]),
                3.0 * TrajectoryExecutor::kTick + 1e-12);
      EXPECT_LE(executor.position()[i], limits[i].max_position + 1e-12);
    }
    v_previous = executor.velocity();
  }
  EXPECT_NEAR(executor.position()[0], 2.0, 1e-6);
  EXPECT_NEAR(executor.position()[2], M_PI, 1e-12);
  EXPECT_GT(executor.counters().max_setpoint_acceleration, 1e3);  // the jump is visible there
}

TEST_F(ExecutorTest, MalformedTrajectoriesAreRejectedAndTheArmKeepsItsCourse) {
  EXPECT_EQ(Send(Command(0.0, {Point(0.5, 0.5)}), 0.0), CommandVerdict::kAccepted);
  EXPECT_EQ(Send(Command(0.0, {Point(0.2, 1.0), Point(0.2, 2.0)}), 0.0), CommandVerdict::kRejected);
  EXPECT_NE(message.find("strictly increasing"), std::string::npos) << message;
  TrajectoryPointCommand short_point = Point(0.1, 1.0);
  short_point.positions = Eigen::VectorXd::Zero(3);
  EXPECT_EQ(Send(Command(0.0, {short_point}), 0.0), CommandVerdict::kRejected);
  TrajectoryPointCommand nan_point = Point(0.1, 1.0);
  nan_point.positions[4] = std::nan("");
  EXPECT_EQ(Send(Command(0.0, {nan_point}), 0.0), CommandVerdict::kRejected);
  TrajectoryPointCommand accelerations_only = Point(0.1, 1.0);
  accelerations_only.accelerations = All(0.0);
  EXPECT_EQ(Send(Command(0.0, {accelerations_only}), 0.0), CommandVerdict::kRejected);
  EXPECT_EQ(executor.counters().trajectories_rejected, 4u);
  executor.AdvanceTo(0.6);
  EXPECT_NEAR(executor.setpoint()[0], 0.5, 1e-12);
}

TEST_F(ExecutorTest, ContinuousCommandsKeepTheSetpointMoving) {
  // A servo sending every 33 ms a point 33 ms ahead with its velocity, plus a braking tail:
  // the setpoint never stops between commands, also when one command comes 10 ms late.
  const double dt = 1.0 / 30.0, v = 0.3;
  double now = 0.0, q = 0.0;
  for (int k = 0; k < 30; ++k) {
    TrajectoryPointCommand next = Point(dt, q + v * dt),
                           tail = Point(dt + 0.1, q + v * dt + v * 0.05);
    next.velocities = All(v);
    tail.velocities = All(0.0);
    EXPECT_EQ(Send(Command(now, {next, tail}), now), CommandVerdict::kAccepted);
    q += v * dt;
    now += dt + (k == 15 ? 0.010 : 0.0);
    executor.AdvanceTo(now);
  }
  const ExecutorCounters& c = executor.counters();
  EXPECT_EQ(c.points_dropped, 0u);
  EXPECT_EQ(c.ticks_setpoint_moving, c.ticks);
  EXPECT_LT(c.max_setpoint_acceleration, 50.0);
}

}  // namespace
}  // namespace pruning_sim
