#include "pruning_sim/trajectory_executor.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace pruning_sim {
namespace {

constexpr double kTimeEpsilon = 1e-9;  // [s] times closer than this are equal

bool SizeOk(const Eigen::VectorXd& values, int n, bool optional) {
  return (optional && values.size() == 0) || (values.size() == n && values.allFinite());
}

}  // namespace

TrajectoryExecutor::TrajectoryExecutor(const std::vector<JointLimit>& limits,
                                       const JointServoParams& servo, double tick)
    : limits_(limits), tick_period_(tick) {
  if (limits.empty()) throw std::invalid_argument("TrajectoryExecutor: no joints");
  if (!(tick > 0.0 && tick <= 0.01))
    throw std::invalid_argument("TrajectoryExecutor: tick must be in (0, 10] ms");
  for (const JointLimit& l : limits) {
    if (!(l.max_position > l.min_position) || !(l.max_velocity > 0) || !(l.max_acceleration > 0)) {
      throw std::invalid_argument(
          "TrajectoryExecutor: need min < max position and positive velocity and acceleration "
          "limits");
    }
  }
  // The driver accepts lookahead_time in [0.03, 0.2] s and gain in [100, 2000]; 0 lookahead
  // is allowed here for tests of the controller rules without the servo's lag.
  if (!(servo.lookahead_time >= 0.0 && servo.lookahead_time <= 0.2)) {
    throw std::invalid_argument("TrajectoryExecutor: servoj lookahead_time must be in [0, 0.2] s");
  }
  if (!(servo.gain >= 100.0 && servo.gain <= 2000.0)) {
    throw std::invalid_argument("TrajectoryExecutor: servoj gain must be in [100, 2000]");
  }
  lag_ = servo.lookahead_time + 1.0 / servo.gain;
  Reset(Eigen::VectorXd::Zero(static_cast<int>(limits.size())));
}

void TrajectoryExecutor::Reset(const Eigen::VectorXd& q) {
  const int n = static_cast<int>(limits_.size());
  if (q.size() != n || !q.allFinite()) {
    throw std::invalid_argument("TrajectoryExecutor::Reset: needs " + std::to_string(n) +
                                " finite positions");
  }
  q_ = q;
  for (int i = 0; i < n; ++i)
    q_[i] = std::clamp(q_[i], limits_[i].min_position, limits_[i].max_position);
  v_ = Eigen::VectorXd::Zero(n);
  hold_q_ = setpoint_ = previous_setpoint_ = q_;
  setpoint_velocity_ = Eigen::VectorXd::Zero(n);
  segments_.clear();
  counters_ = ExecutorCounters();
  trajectory_time_ = 0.0;  // relative to the reset: the same numbers whenever a trial starts
}

void TrajectoryExecutor::JumpTo(double t) {
  const uint64_t tick = static_cast<uint64_t>(std::ceil(t / tick_period_ - 1e-6));
  tick_ = std::max(tick_, tick);
}

void TrajectoryExecutor::SetSpeedScaling(double factor) {
  if (!(factor >= 0.0 && factor <= 1.0)) {
    throw std::invalid_argument("speed scaling factor must be in [0, 1]");
  }
  speed_scaling_ = factor;
}

std::string TrajectoryExecutor::Validate(const TrajectoryCommand& command) const {
  const int n = static_cast<int>(limits_.size());
  if (!std::isfinite(command.start_time) || command.start_time < 0.0)
    return "start time is not a valid time";
  double previous = -1.0;
  for (size_t k = 0; k < command.points.size(); ++k) {
    const TrajectoryPointCommand& p = command.points[k];
    const std::string point = "point " + std::to_string(k) + ": ";
    if (!SizeOk(p.positions, n, false))
      return point + "needs " + std::to_string(n) + " finite positions";
    if (!SizeOk(p.velocities, n, true))
      return point + "velocities must be empty or " + std::to_string(n) + " finite values";
    if (!SizeOk(p.accelerations, n, true))
      return point + "accelerations must be empty or " + std::to_string(n) + " finite values";
    if (p.accelerations.size() > 0 && p.velocities.size() == 0)
      return point + "accelerations need velocities";
    // ros_control's isTimeStrictlyIncreasing: the message is invalid otherwise.
    if (!std::isfinite(p.time_from_start) || p.time_from_start < 0.0 ||
        p.time_from_start <= previous) {
      return point + "time_from_start must be >= 0 and strictly increasing";
    }
    previous = p.time_from_start;
  }
  return "";
}

std::string TrajectoryExecutor::CheckPositionLimits(const Eigen::VectorXd& q) const {
  for (size_t i = 0; i < limits_.size(); ++i) {
    const JointLimit& l = limits_[i];
    const double value = q[static_cast<int>(i)];
    if (value < l.min_position || value > l.max_position) {
      const std::vector<std::string>& names = pruning_description::ArmJointNames();
      std::ostringstream os;
      os << (names.size() == limits_.size() ? names[i] : "joint " + std::to_string(i)) << " at "
         << value << " rad is outside its limits [" << l.min_position << ", " << l.max_position
         << "]";
      return os.str();
    }
  }
  return "";
}

CommandVerdict TrajectoryExecutor::Receive(const TrajectoryCommand& command, double now,
                                           std::string* message) {
  const std::string invalid = Validate(command);
  if (!invalid.empty()) {
    ++counters_.trajectories_rejected;
    *message = "trajectory rejected: " + invalid;
    return CommandVerdict::kRejected;
  }
  if (command.points.empty()) {  // ros_control: setHoldPosition, stop_trajectory_duration 0
    segments_.clear();
    hold_q_ = q_;
    ++counters_.trajectories_accepted;
    *message = "empty trajectory: holding";
    return CommandVerdict::kHold;
  }
  const double start = command.start_time == 0.0 ? now : command.start_time;
  size_t first = 0;
  while (first < command.points.size() &&
         start + command.points[first].time_from_start <= now + kTimeEpsilon) {
    ++first;
  }
  counters_.points_dropped += first;
  if (first == command.points.size()) {
    ++counters_.trajectories_dropped;
    std::ostringstream os;
    os << "dropping all " << command.points.size()
       << " trajectory point(s), as they occur before the current time (last point "
       << now - (start + command.points.back().time_from_start) << " s in the past)";
    *message = os.str();
    return CommandVerdict::kDroppedAll;
  }
  // Trajectory time of the message's start: its offset from now in real time, added to the
  // scaled clock (as the scaled controller maps a message onto its uptime).
  const double now_in_trajectory = trajectory_time_ + speed_scaling_ * (now - time());
  const double start_in_trajectory = now_in_trajectory + (start - now);
  State from;
  from.time = std::max(now_in_trajectory, start_in_trajectory);
  Sample(from.time, &from.q, &from.v, &from.a);
  from.order = 3;
  // The old trajectory stays in force until the new one starts (a start in the future).
  std::vector<Segment> segments;
  for (const Segment& segment : segments_) {
    if (segment.start.time < from.time - kTimeEpsilon) segments.push_back(segment);
  }
  for (size_t k = first; k < command.points.size(); ++k) {
    const TrajectoryPointCommand& p = command.points[k];
    State to;
    to.time = start_in_trajectory + p.time_from_start;
    to.q = p.positions;
    to.order = 1 + (p.velocities.size() > 0) + (p.accelerations.size() > 0);
    to.v = p.velocities.size() ? p.velocities : Eigen::VectorXd::Zero(p.positions.size());
    to.a = p.accelerations.size() ? p.accelerations : Eigen::VectorXd::Zero(p.positions.size());
    segments.push_back({from, to});
    from = to;
  }
  segments_ = std::move(segments);
  ++counters_.trajectories_accepted;
  *message = first ? "dropped the first " + std::to_string(first) +
                         " point(s), as they occur before the current time"
                   : "accepted";
  std::string first_outside;  // the first executed point outside the limits says it
  for (size_t k = first; k < command.points.size(); ++k) {
    const std::string outside = CheckPositionLimits(command.points[k].positions);
    if (outside.empty()) continue;
    ++counters_.points_beyond_limits;
    if (first_outside.empty()) first_outside = "point " + std::to_string(k) + ": " + outside;
  }
  if (!first_outside.empty()) *message += "; " + first_outside + ": the joint stops at its limit";
  return CommandVerdict::kAccepted;
}

void TrajectoryExecutor::Sample(double t, Eigen::VectorXd* q, Eigen::VectorXd* v,
                                Eigen::VectorXd* a) const {
  const int n = static_cast<int>(limits_.size());
  *v = Eigen::VectorXd::Zero(n);
  *a = Eigen::VectorXd::Zero(n);
  if (segments_.empty()) {
    *q = hold_q_;
    return;
  }
  if (t <= segments_.front().start.time) {
    *q = segments_.front().start.q;
    return;
  }
  size_t i = 0;
  while (i + 1 < segments_.size() && segments_[i + 1].start.time <= t) ++i;
  const State& s0 = segments_[i].start;
  const State& s1 = segments_[i].end;
  if (t >= s1.time) {  // a position controller holds the point's position
    *q = s1.q;
    return;
  }
  const double T = s1.time - s0.time, s = t - s0.time;
  const int order = std::min(s0.order, s1.order);  // as QuinticSplineSegment: both ends decide
  if (order == 1) {
    *q = s0.q + (s1.q - s0.q) * (s / T);
    *v = (s1.q - s0.q) / T;
    return;
  }
  *q = Eigen::VectorXd(n);
  for (int j = 0; j < n; ++j) {
    // Polynomial c0 + c1 s + ... matching position, velocity (and acceleration) at both ends.
    double c[6] = {s0.q[j], s0.v[j], 0, 0, 0, 0};
    const double dq = s1.q[j] - s0.q[j];
    if (order == 2) {
      c[2] = (3 * dq - (2 * s0.v[j] + s1.v[j]) * T) / (T * T);
      c[3] = (-2 * dq + (s0.v[j] + s1.v[j]) * T) / (T * T * T);
    } else {
      const double T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
      c[2] = 0.5 * s0.a[j];
      c[3] = (20 * dq - (8 * s1.v[j] + 12 * s0.v[j]) * T - (3 * s0.a[j] - s1.a[j]) * T2) / (2 * T3);
      c[4] = (-30 * dq + (14 * s1.v[j] + 16 * s0.v[j]) * T + (3 * s0.a[j] - 2 * s1.a[j]) * T2) /
             (2 * T4);
      c[5] = (12 * dq - 6 * (s1.v[j] + s0.v[j]) * T - (s0.a[j] - s1.a[j]) * T2) / (2 * T5);
    }
    (*q)[j] = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
    (*v)[j] = c[1] + s * (2 * c[2] + s * (3 * c[3] + s * (4 * c[4] + s * 5 * c[5])));
    (*a)[j] = 2 * c[2] + s * (6 * c[3] + s * (12 * c[4] + s * 20 * c[5]));
  }
}

void TrajectoryExecutor::Tick() {
  ++tick_;
  trajectory_time_ += speed_scaling_ * tick_period_;
  Eigen::VectorXd unused_v, unused_a;
  previous_setpoint_ = setpoint_;
  Sample(trajectory_time_, &setpoint_, &unused_v, &unused_a);
  const Eigen::VectorXd setpoint_velocity = (setpoint_ - previous_setpoint_) / tick_period_;
  const double setpoint_acceleration =
      ((setpoint_velocity - setpoint_velocity_) / tick_period_).cwiseAbs().maxCoeff();
  counters_.max_setpoint_acceleration =
      std::max(counters_.max_setpoint_acceleration, setpoint_acceleration);
  setpoint_velocity_ = setpoint_velocity;
  ++counters_.ticks;
  if ((setpoint_ - previous_setpoint_).cwiseAbs().maxCoeff() > 1e-9)
    ++counters_.ticks_setpoint_moving;

  for (int i = 0; i < q_.size(); ++i) {
    const JointLimit& l = limits_[i];
    const double e = setpoint_[i] - q_[i];
    const double a_h = l.max_acceleration * tick_period_;
    // The servo's lag, never faster than the braking speed that still stops at the setpoint.
    double speed = lag_ > 0.0 ? std::abs(e) / lag_ : std::abs(e) / tick_period_;
    const double braking =
        std::sqrt(2.0 * l.max_acceleration * std::abs(e) + 0.25 * a_h * a_h) - 0.5 * a_h;
    speed = std::min({speed, braking, std::abs(e) / tick_period_, l.max_velocity});
    const double v_des = std::copysign(speed, e);
    v_[i] += std::clamp(v_des - v_[i], -a_h, a_h);
    q_[i] = std::clamp(q_[i] + v_[i] * tick_period_, l.min_position, l.max_position);
  }
}

void TrajectoryExecutor::AdvanceTo(double t) {
  while (static_cast<double>(tick_ + 1) * tick_period_ <= t + kTimeEpsilon) Tick();
}

}  // namespace pruning_sim
