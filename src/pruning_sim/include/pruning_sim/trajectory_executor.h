// The arm as ur_robot_driver drives it: the scaled JointTrajectoryController of ros_control
// and the UR's own joint servo (servoj). ROS-free; docs/controller.md gives the rules and
// where each comes from.
//
// - A trajectory starts at its start time (header.stamp; 0 = when it arrives). Its points
//   whose time (start + time_from_start) has passed on arrival are dropped and counted; when
//   every point has passed, the whole trajectory is dropped and the old one goes on.
// - A new trajectory replaces the old one from max(arrival, start time): the old one runs
//   until then and the new one starts from the old one's state at that moment.
// - An empty trajectory holds the arm where it is.
// - Between points the setpoint is a line (positions only), a cubic (positions and
//   velocities) or a quintic (positions, velocities and accelerations); after the last point
//   it holds that point's position.
// - Speed scaling: the trajectory's clock runs at the scaling factor (0 = paused).
// - Every 2 ms (the UR's 500 Hz loop) the joint servo follows the setpoint through a first-order
//   lag of time constant lookahead_time + 1 / gain, within the joint velocity, acceleration
//   and position limits.
#ifndef PRUNING_SIM_TRAJECTORY_EXECUTOR_H_
#define PRUNING_SIM_TRAJECTORY_EXECUTOR_H_

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pruning_sim/arm_model.h"

namespace pruning_sim {

// One point of a joint trajectory, in the executor's joint order
// (pruning_description::ArmJointNames()).
struct TrajectoryPointCommand {
  double time_from_start = 0.0;   // [s] of trajectory (scaled) time after the start
  Eigen::VectorXd positions;      // [rad]
  Eigen::VectorXd velocities;     // [rad/s]; empty = not given
  Eigen::VectorXd accelerations;  // [rad/s^2]; empty = not given (needs velocities)
};

struct TrajectoryCommand {
  double start_time = 0.0;                     // header.stamp [s]; 0 = start on arrival
  std::vector<TrajectoryPointCommand> points;  // empty = hold where the arm is
};

// The UR joint servo that ur_robot_driver drives with servoj (its launch arguments).
struct JointServoParams {
  double lookahead_time = 0.03;  // servoj lookahead_time [s], the driver's default
  double gain = 2000.0;          // servoj gain (proportional, [1/s]), the driver's default
};

enum class CommandVerdict {
  kAccepted,    // executing (maybe with its first points dropped)
  kHold,        // empty trajectory: holding
  kDroppedAll,  // every point had passed: ignored, the old trajectory goes on
  kRejected,    // malformed: ignored
};

// Counters since the last Reset().
struct ExecutorCounters {
  uint64_t trajectories_accepted = 0;      // kAccepted and kHold
  uint64_t trajectories_dropped = 0;       // kDroppedAll
  uint64_t trajectories_rejected = 0;      // kRejected
  uint64_t points_dropped = 0;             // points already passed on arrival
  uint64_t points_beyond_limits = 0;       // executed points with a position outside the limits
  uint64_t ticks = 0;                      // 2 ms servo ticks
  uint64_t ticks_setpoint_moving = 0;      // ticks in which the setpoint moved
  double max_setpoint_acceleration = 0.0;  // largest |d2 setpoint / dt2| of any joint [rad/s^2]
};

class TrajectoryExecutor {
 public:
  static constexpr double kTick = 0.002;  // [s] the UR control loop period (500 Hz)

  // Throws std::invalid_argument on bad limits or servo parameters. tick: the servo's period
  // [s]; the simulator uses the one nearest 2 ms that divides its camera period, so that every
  // frame sees the same phase of the ticks (reruns are identical whenever a trial starts).
  TrajectoryExecutor(const std::vector<JointLimit>& limits, const JointServoParams& servo,
                     double tick = kTick);

  // The arm at rest at q (clamped into the limits), no trajectory, counters zero, the
  // trajectory clock at 0. Time goes on.
  void Reset(const Eigen::VectorXd& q);
  // Moves the tick clock forward to the tick at or after t [s], nothing else (a clock jump).
  void JumpTo(double t);
  // "" when q lies within the joint position limits, else which joint is outside and by what.
  std::string CheckPositionLimits(const Eigen::VectorXd& q) const;
  // A trajectory arriving at time now [s] (>= time()); message says what happened to it. A point
  // outside the position limits is executed up to the limit (the joint stops there) and
  // counted (points_beyond_limits), and message says so.
  CommandVerdict Receive(const TrajectoryCommand& command, double now, std::string* message);
  // The speed scaling factor in [0, 1]; throws std::invalid_argument outside.
  void SetSpeedScaling(double factor);
  // Runs the 2 ms ticks up to time t [s] (the last tick at or before t).
  void AdvanceTo(double t);

  double time() const { return static_cast<double>(tick_) * tick_period_; }  // of the last tick [s]
  double tick() const { return tick_period_; }
  double speed_scaling() const { return speed_scaling_; }
  const Eigen::VectorXd& position() const { return q_; }
  const Eigen::VectorXd& velocity() const { return v_; }
  const Eigen::VectorXd& setpoint() const { return setpoint_; }
  const ExecutorCounters& counters() const { return counters_; }
  const std::vector<JointLimit>& limits() const { return limits_; }

 private:
  // The state at a point of the trajectory; order 1 = positions, 2 = + velocities,
  // 3 = + accelerations.
  struct State {
    double time = 0.0;  // trajectory (scaled) time [s]
    Eigen::VectorXd q, v, a;
    int order = 1;
  };
  // One spline between two states; it is in force from start.time until the next segment's
  // start (a replacement cuts it there), the last one holds its end position afterwards.
  struct Segment {
    State start, end;
  };
  std::string Validate(const TrajectoryCommand& command) const;
  // Setpoint position, velocity and acceleration at trajectory time t.
  void Sample(double t, Eigen::VectorXd* q, Eigen::VectorXd* v, Eigen::VectorXd* a) const;
  void Tick();

  std::vector<JointLimit> limits_;
  double lag_ = 0.0;            // servo lag time constant [s]
  double tick_period_ = kTick;  // [s]
  uint64_t tick_ = 0;
  double trajectory_time_ = 0.0;  // the scaled clock at the last tick [s]
  double speed_scaling_ = 1.0;
  std::vector<Segment> segments_;  // empty: hold hold_q_
  Eigen::VectorXd hold_q_;
  Eigen::VectorXd q_, v_, setpoint_, previous_setpoint_, setpoint_velocity_;
  ExecutorCounters counters_;
};

}  // namespace pruning_sim

#endif  // PRUNING_SIM_TRAJECTORY_EXECUTOR_H_
