// The run state machine IDLE / ALIGNING / APPROACHING / REACHED / LOST / FAULT (docs/controller.md,
// docs/bad_input.md). It only decides whether the arm may move this cycle and whether it may
// advance; the laws decide how. ROS-free.
//
//   IDLE --Start--> ALIGNING <--> APPROACHING --depth <= stop--> REACHED (holds)
//   target unseen (any moving phase): hold at once; LOST after N frames; FAULT after a timeout
//   LOST --seen again--> ALIGNING;  stale inputs: hold; FAULT after a timeout
//   run timeout, repeated IK failure, no depth for too long --> FAULT (holds until Start/Abort)
#ifndef PRUNING_VISP_SERVO_SERVO_STATE_MACHINE_H_
#define PRUNING_VISP_SERVO_SERVO_STATE_MACHINE_H_

#include <cmath>
#include <string>

#include "pruning_visp_servo/control_law.h"
#include "pruning_visp_servo/servo_params.h"

namespace pruning_visp_servo {

// Values equal pruning_msgs/ServoState's constants.
enum class Phase {
  kIdle = 0,
  kAligning = 1,
  kApproaching = 2,
  kReached = 3,
  kLost = 4,
  kFault = 5,
};
std::string ToString(Phase phase);

// What one cycle saw, already reduced to facts.
struct CycleObservation {
  double now = 0.0;           // clock of the cycle [s] (sim time under use_sim_time)
  bool inputs_stale = false;  // tracked points / joint states too old or not fresh
  std::string stale_reason;
  bool target_seen = false;  // target present, visible, confident
  std::string unseen_reason;
  double pixel_error = 0.0;  // [px], when seen
  bool depth_valid = false;
  double depth = 0.0;  // [m], when valid
  bool depth_mostly_empty = false;
  // Branch radius compensated [m]: the stop is at stop_depth - branch_radius (0: none).
  double branch_radius = 0.0;
  // With cut orientation: the angle between the blade plane and the cut plane [rad]; NaN
  // while not controlled (no orientation, or no branch axis yet). REACHED waits for it to be
  // within orientation/tolerance as for the centring.
  double cut_plane_error = NAN;
};

// What the cycle may do.
struct Verdict {
  Phase phase = Phase::kIdle;
  bool may_move = false;  // false: hold the current joint positions
  bool advance = false;   // may move forward (APPROACHING)
  std::string reason;
};

// Transitions of one run; time comes from the observations (no clock inside).
class ServoStateMachine {
 public:
  explicit ServoStateMachine(const ServoParams& params) : params_(params) {}

  // stop_rule: the run's law's (ControlLaw::stop_rule).
  void Start(double now, StopRule stop_rule);
  void Abort(const std::string& reason);
  Verdict Update(const CycleObservation& observation);
  // Called by a timer: FAULT when a moving run got no cycle for safety/fault_timeout.
  bool Watchdog(double now);
  // IK outcome of a cycle that was allowed to move.
  void ReportIkFailure(const std::string& reason);
  void ReportIkSuccess() { ik_failures_ = 0; }
  // A failure that ends the run at once (e.g. a joint jump).
  void Fault(const std::string& reason);

  Phase phase() const { return phase_; }
  const std::string& reason() const { return reason_; }
  bool running() const {
    return phase_ == Phase::kAligning || phase_ == Phase::kApproaching || phase_ == Phase::kLost;
  }
  unsigned cycles() const { return cycles_; }
  double last_valid_depth() const { return last_valid_depth_; }
  double last_valid_depth_time() const { return last_valid_depth_time_; }

 private:
  Verdict Hold(const std::string& reason);

  ServoParams params_;
  StopRule stop_rule_;
  Phase phase_ = Phase::kIdle;
  std::string reason_ = "no run";
  double run_start_ = 0.0;
  double last_cycle_ = 0.0;
  double stale_since_ = -1.0;
  double lost_since_ = -1.0;
  int unseen_frames_ = 0;
  int ik_failures_ = 0;
  int settle_cycles_ = 0;
  unsigned cycles_ = 0;
  double last_valid_depth_ = 0.0;  // 0: none yet this run
  double last_valid_depth_time_ = 0.0;
};

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_SERVO_STATE_MACHINE_H_
