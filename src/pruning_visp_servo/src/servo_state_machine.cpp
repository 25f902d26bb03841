#include "pruning_visp_servo/servo_state_machine.h"

#include <cstdio>

namespace pruning_visp_servo {
namespace {

std::string Seconds(double seconds) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.2f s", seconds);
  return buffer;
}

}  // namespace

std::string ToString(Phase phase) {
  switch (phase) {
    case Phase::kIdle:
      return "IDLE";
    case Phase::kAligning:
      return "ALIGNING";
    case Phase::kApproaching:
      return "APPROACHING";
    case Phase::kReached:
      return "REACHED";
    case Phase::kLost:
      return "LOST";
    case Phase::kFault:
      return "FAULT";
  }
  return "UNKNOWN";
}

void ServoStateMachine::Start(double now, StopRule stop_rule) {
  stop_rule_ = stop_rule;
  phase_ = params_.align_before_approach ? Phase::kAligning : Phase::kApproaching;
  reason_ = "run started";
  run_start_ = now;
  last_cycle_ = now;
  stale_since_ = -1.0;
  lost_since_ = -1.0;
  unseen_frames_ = 0;
  ik_failures_ = 0;
  settle_cycles_ = 0;
  cycles_ = 0;
  last_valid_depth_ = 0.0;
  last_valid_depth_time_ = now;
}

void ServoStateMachine::Abort(const std::string& reason) {
  phase_ = Phase::kIdle;
  reason_ = reason.empty() ? "aborted" : "aborted: " + reason;
}

void ServoStateMachine::Fault(const std::string& reason) {
  phase_ = Phase::kFault;
  reason_ = reason;
}

Verdict ServoStateMachine::Hold(const std::string& reason) {
  Verdict verdict;
  verdict.phase = phase_;
  verdict.reason = reason;
  return verdict;
}

bool ServoStateMachine::Watchdog(double now) {
  if (!running()) return false;
  if (now - last_cycle_ > params_.fault_timeout) {
    Fault("no tracked points for " + Seconds(now - last_cycle_));
    return true;
  }
  return false;
}

void ServoStateMachine::ReportIkFailure(const std::string& reason) {
  ++ik_failures_;
  if (ik_failures_ >= params_.max_ik_failures) {
    Fault("IK failed " + std::to_string(ik_failures_) + " cycles in a row: " + reason);
  } else {
    reason_ = "IK failed (holding): " + reason;
  }
}

Verdict ServoStateMachine::Update(const CycleObservation& o) {
  if (!running()) return Hold(reason_);
  ++cycles_;
  last_cycle_ = o.now;
  if (o.now - run_start_ > params_.run_timeout) {
    Fault("run timeout after " + Seconds(o.now - run_start_));
    return Hold(reason_);
  }
  // Stale inputs: hold; FAULT when it lasts.
  if (o.inputs_stale) {
    if (stale_since_ < 0.0) stale_since_ = o.now;
    if (o.now - stale_since_ > params_.fault_timeout) {
      Fault("inputs stale for " + Seconds(o.now - stale_since_) + ": " + o.stale_reason);
      return Hold(reason_);
    }
    reason_ = "holding, stale input: " + o.stale_reason;
    return Hold(reason_);
  }
  stale_since_ = -1.0;
  // Target not seen: hold at once; LOST after N frames; FAULT when LOST lasts.
  if (!o.target_seen) {
    ++unseen_frames_;
    if (phase_ != Phase::kLost && unseen_frames_ >= params_.lost_after_frames) {
      phase_ = Phase::kLost;
      lost_since_ = o.now;
    }
    if (phase_ == Phase::kLost && o.now - lost_since_ > params_.lost_timeout) {
      Fault("target lost for " + Seconds(o.now - lost_since_) + ": " + o.unseen_reason);
      return Hold(reason_);
    }
    reason_ = (phase_ == Phase::kLost ? "target lost: " : "target not seen (holding): ") +
              o.unseen_reason;
    return Hold(reason_);
  }
  unseen_frames_ = 0;
  if (phase_ == Phase::kLost) {
    phase_ = params_.align_before_approach ? Phase::kAligning : Phase::kApproaching;
    reason_ = "target seen again";
  }
  // Depth bookkeeping (never used when invalid).
  if (o.depth_valid) {
    last_valid_depth_ = o.depth;
    last_valid_depth_time_ = o.now;
  } else {
    if (o.depth_mostly_empty && last_valid_depth_ > 0.0 &&
        last_valid_depth_ < params_.depth.min_z + 0.02) {
      Fault("target nearer than the depth sensor's min-Z (last valid depth " +
            std::to_string(last_valid_depth_) + " m)");
      return Hold(reason_);
    }
    if (o.now - last_valid_depth_time_ > params_.depth_timeout) {
      Fault("no valid depth at the target for " + Seconds(o.now - last_valid_depth_time_));
      return Hold(reason_);
    }
  }
  // Stop at the depth (docs/controller.md, "The stop"): by the law's stop rule, on depth alone
  // or also waiting for the centring (or reach_settle_cycles at the stop depth); at once if
  // the target is nearer than the stop depth.
  const double stop_depth = params_.stop_depth - o.branch_radius;
  if (o.depth_valid && o.depth <= stop_depth + params_.stop_depth_tolerance) {
    ++settle_cycles_;
    const bool centred = o.pixel_error <= params_.reach_pixel_tolerance_px &&
                         !(o.cut_plane_error > params_.orientation.tolerance);
    if (!stop_rule_.wait_for_centring || centred || settle_cycles_ >= params_.reach_settle_cycles ||
        o.depth < stop_depth - params_.stop_depth_tolerance) {
      phase_ = Phase::kReached;
      char text[160];
      std::snprintf(text, sizeof(text), "stop depth reached: %.3f m, pixel error %.1f px", o.depth,
                    o.pixel_error);
      reason_ = text;
      if (std::isfinite(o.cut_plane_error)) {
        std::snprintf(text, sizeof(text), ", blade %.1f deg off the cut plane",
                      o.cut_plane_error * 180.0 / M_PI);
        reason_ += text;
      }
      if (o.branch_radius > 0.0) {
        std::snprintf(text, sizeof(text), " (branch radius %.1f mm compensated)",
                      1e3 * o.branch_radius);
        reason_ += text;
      }
      return Hold(reason_);
    }
  } else {
    settle_cycles_ = 0;
  }
  // Align / approach hysteresis.
  if (params_.align_before_approach) {
    if (phase_ == Phase::kAligning && o.pixel_error <= params_.align_threshold_px) {
      phase_ = Phase::kApproaching;
    } else if (phase_ == Phase::kApproaching && o.pixel_error > params_.realign_threshold_px) {
      phase_ = Phase::kAligning;
    }
  }
  reason_ = phase_ == Phase::kApproaching ? "" : "centring the target";
  Verdict verdict;
  verdict.phase = phase_;
  verdict.may_move = true;
  verdict.advance = phase_ == Phase::kApproaching;
  verdict.reason = reason_;
  return verdict;
}

}  // namespace pruning_visp_servo
