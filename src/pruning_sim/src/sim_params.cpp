#include "pruning_sim/sim_params.h"

namespace pruning_sim {
namespace {

using pruning_description::ArmJointNames;
using pruning_description::ParamReader;

void ReadNodeParams(ParamReader* r, NodeConfig* node, SimConfig* sim) {
  r->Get("mode", &node->mode);
  r->Get("lockstep_timeout", &node->lockstep_timeout);
  r->Get("lockstep_answer_topic", &node->answer_topic);
  r->Get("camera_latency", &node->camera_latency);
  int seed = static_cast<int>(sim->seed);
  r->Get("seed", &seed);
  if (seed < 0) r->Bad("seed", "must be >= 0, got " + std::to_string(seed));
  sim->seed = static_cast<uint32_t>(seed);
  r->Accept("urdf_path");  // read by pruning_sim_node's main
}

void ReadStartPose(ParamReader* r, SimConfig* sim) {
  const std::vector<std::string>& names = ArmJointNames();
  if (!r->Require("start_joint_positions", "is required (a map joint name -> rad)")) return;
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string key = "start_joint_positions/" + names[i];
    if (r->Require(key, "is missing")) r->Get(key, &sim->start_q[static_cast<int>(i)]);
  }
}

// ~camera is pruning_description/config/d435_640x480.yaml.
void ReadCamera(ParamReader* r, SimConfig* sim) {
  r->Require("camera/fx", "missing: load d435_640x480.yaml into ~camera");
  r->Accept("camera/distortion_model");  // the simulated camera is distortion-free
  r->Accept("camera/distortion");
  r->Get("camera/image_width", &sim->camera.width);
  r->Get("camera/image_height", &sim->camera.height);
  r->Get("camera/fx", &sim->camera.fx);
  r->Get("camera/fy", &sim->camera.fy);
  r->Get("camera/cx", &sim->camera.cx);
  r->Get("camera/cy", &sim->camera.cy);
  double frame_rate = 1.0 / sim->dt;
  r->Get("camera/frame_rate", &frame_rate);
  if (!(frame_rate > 0)) r->Bad("camera/frame_rate", "must be > 0");
  sim->dt = 1.0 / frame_rate;
  r->Get("camera/depth/min_z", &sim->depth.min_z);
  r->Get("camera/depth/max_z", &sim->depth.max_z);
  r->Get("camera/depth/baseline", &sim->depth.baseline);
  r->Get("camera/depth/subpixel", &sim->depth.subpixel);
  r->Get("camera/depth/noise_factor", &sim->depth.noise_factor);
  r->Get("camera/depth/depth_unit", &sim->depth.depth_unit);
}

// ~joint_limits is pruning_description/config/ur5e_joint_limits.yaml.
void ReadArm(ParamReader* r, SimConfig* sim) {
  const std::vector<std::string>& names = ArmJointNames();
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string base = "joint_limits/joints/" + names[i] + "/";
    r->Require(base + "max_velocity", "missing: load ur5e_joint_limits.yaml into ~joint_limits");
    r->Accept(base + "max_effort");  // the simulated arm is position-controlled
    JointLimit& l = sim->joint_limits[i];
    r->Get(base + "min_position", &l.min_position);
    r->Get(base + "max_position", &l.max_position);
    r->Get(base + "max_velocity", &l.max_velocity);
    r->Get(base + "max_acceleration", &l.max_acceleration);
  }
  r->Get("controller/velocity_scale", &sim->velocity_scale);
  r->Get("controller/acceleration_scale", &sim->acceleration_scale);
  r->Get("controller/servoj_lookahead_time", &sim->joint_servo.lookahead_time);
  r->Get("controller/servoj_gain", &sim->joint_servo.gain);
  r->Get("controller/speed_scaling", &sim->speed_scaling);
}

void ReadOrchard(ParamReader* r, OrchardParams* o) {
  r->Get("orchard/num_trees", &o->num_trees);
  r->Get("orchard/row_y", &o->row_y);
  r->Get("orchard/center_x", &o->center_x);
  r->Get("orchard/spacing_min", &o->spacing_min);
  r->Get("orchard/spacing_max", &o->spacing_max);
  r->Get("orchard/leader_height_min", &o->leader_height_min);
  r->Get("orchard/leader_height_max", &o->leader_height_max);
  r->Get("orchard/leader_base_diameter", &o->leader_base_diameter);
  r->Get("orchard/leader_top_diameter", &o->leader_top_diameter);
  r->Get("orchard/first_lateral_min", &o->first_lateral_min);
  r->Get("orchard/first_lateral_max", &o->first_lateral_max);
  r->Get("orchard/lateral_gap_min", &o->lateral_gap_min);
  r->Get("orchard/lateral_gap_max", &o->lateral_gap_max);
  r->Get("orchard/lateral_diameter_min", &o->lateral_diameter_min);
  r->Get("orchard/lateral_diameter_max", &o->lateral_diameter_max);
  r->Get("orchard/lateral_length_min", &o->lateral_length_min);
  r->Get("orchard/lateral_length_max", &o->lateral_length_max);
  r->Get("orchard/along_row_fraction", &o->along_row_fraction);
  r->Get("orchard/max_sub_branches", &o->max_sub_branches);
  r->Get("orchard/stub_length", &o->stub_length);
  r->Get("orchard/num_wires", &o->num_wires);
  r->Get("orchard/wire_low", &o->wire_low);
  r->Get("orchard/wire_high", &o->wire_high);
  r->Get("orchard/wire_diameter", &o->wire_diameter);
  r->Get("orchard/wire_offset_y", &o->wire_offset_y);
  r->Get("orchard/trees_per_post", &o->trees_per_post);
  r->Get("orchard/post_diameter", &o->post_diameter);
  r->Get("orchard/post_height", &o->post_height);
  r->Get("orchard/tube_sides", &o->tube_sides);
  r->Get("orchard/leader_sway", &o->leader_sway);
  r->Get("orchard/background_rows", &o->background_rows);
  r->Get("orchard/row_spacing", &o->row_spacing);
  r->Get("orchard/background_trees", &o->background_trees);
  r->Get("orchard/background_tube_sides", &o->background_tube_sides);
}

// What moves in the scene besides the arm (wind, the occluder) and the calibration board.
void ReadSceneExtras(ParamReader* r, SimConfig* sim) {
  r->Get("wind/amplitude", &sim->wind.amplitude);
  r->Get("wind/frequency", &sim->wind.frequency);
  OccluderParams& oc = sim->occluder;
  r->Get("occluder/enabled", &oc.enabled);
  r->Get("occluder/mode", &oc.mode);
  r->Get("occluder/y", &oc.y);
  r->Get("occluder/x_center", &oc.x_center);
  r->Get("occluder/z_center", &oc.z_center);
  r->Get("occluder/length", &oc.length);
  r->Get("occluder/diameter", &oc.diameter);
  r->Get("occluder/tilt", &oc.tilt);
  r->Get("occluder/sweep", &oc.sweep);
  r->Get("occluder/period", &oc.period);
  r->Get("occluder/crossing_gap_min", &oc.crossing_gap_min);
  r->Get("occluder/crossing_gap_max", &oc.crossing_gap_max);
  r->Get("occluder/crossing_time_min", &oc.crossing_time_min);
  r->Get("occluder/crossing_time_max", &oc.crossing_time_max);
  r->Get("occluder/crossing_tilt_max", &oc.crossing_tilt_max);
  r->Get("occluder/crossing_speed", &oc.crossing_speed);
  CalibrationBoardParams& board = sim->calibration_board;
  r->Get("calibration_board/enabled", &board.enabled);
  r->Get("calibration_board/inner_columns", &board.inner_columns);
  r->Get("calibration_board/inner_rows", &board.inner_rows);
  r->Get("calibration_board/square", &board.square);
  r->Get("calibration_board/xyz", &board.xyz);
  r->Get("calibration_board/rpy", &board.rpy);
}

void ReadChecksAndRenderer(ParamReader* r, SimConfig* sim) {
  r->Get("approach/corridor_radius", &sim->approach.corridor_radius);
  r->Get("approach/end_margin", &sim->approach.end_margin);
  r->Get("approach/centring_samples", &sim->approach.centring_samples);
  r->Get("approach/stop_depth", &sim->approach.stop_depth);
  r->Get("approach/advance_samples", &sim->approach.advance_samples);
  r->Get("approach/turn_samples", &sim->approach.turn_samples);
  r->Get("approach/sway_phases", &sim->approach.sway_phases);
  r->Get("approach/arm_clearance", &sim->approach.arm_clearance);
  r->Get("approach/shear_links", &sim->approach.shear_links);
  r->Get("approach/blade_frame", &sim->approach.blade_frame);
  r->Get("renderer/egl_device", &sim->renderer.egl_device);
  r->Get("renderer/near_clip", &sim->renderer.near_clip);
  r->Get("renderer/far_clip", &sim->renderer.far_clip);
  r->Get("renderer/sky_color", &sim->renderer.sky_color);
  r->Get("renderer/shadows", &sim->renderer.shadows);
  r->Get("renderer/shadow_map_size", &sim->renderer.shadow_map_size);
  r->Get("renderer/shadow_extent", &sim->renderer.shadow_extent);
  r->Get("renderer/shadow_look_ahead", &sim->renderer.shadow_look_ahead);
  LightParams& l = sim->light;
  r->Get("light/sun_direction", &l.sun_direction);
  r->Get("light/per_trial", &l.per_trial);
  r->Get("light/sun_elevation_min", &l.sun_elevation_min);
  r->Get("light/sun_elevation_max", &l.sun_elevation_max);
  r->Get("light/sun_azimuth_min", &l.sun_azimuth_min);
  r->Get("light/sun_azimuth_max", &l.sun_azimuth_max);
  r->Get("light/sun_strength_min", &l.sun_strength_min);
  r->Get("light/sun_strength_max", &l.sun_strength_max);
  r->Get("light/exposure_min", &l.exposure_min);
  r->Get("light/exposure_max", &l.exposure_max);
  r->Get("light/exposure_variation", &l.exposure_variation);
  r->Get("light/exposure_period", &l.exposure_period);
  r->Get("contacts/excluded_links", &sim->contact_excluded_links);
}

}  // namespace

std::vector<std::string> NodeConfigErrors(const NodeConfig& node) {
  pruning_description::ParamChecks checks;
  checks.Check(node.mode == "lockstep" || node.mode == "realtime", "mode",
               "must be lockstep | realtime", node.mode);
  checks.Check(node.lockstep_timeout > 0, "lockstep_timeout", "must be > 0 s",
               node.lockstep_timeout);
  checks.Rule(!node.answer_topic.empty(), "lockstep_answer_topic", "must name a topic");
  checks.Check(node.camera_latency >= 0.0 && node.camera_latency <= 0.5, "camera_latency",
               "must be in [0, 0.5] s", node.camera_latency);
  return checks.errors();
}

void ReadSimParams(ParamReader* reader, NodeConfig* node, SimConfig* sim) {
  ReadNodeParams(reader, node, sim);
  ReadStartPose(reader, sim);
  ReadCamera(reader, sim);
  ReadArm(reader, sim);
  ReadOrchard(reader, &sim->orchard);
  ReadSceneExtras(reader, sim);
  ReadChecksAndRenderer(reader, sim);
  reader->RefuseUnknownKeys();
  // Every problem at once: what could not be read, then what the node and the simulator refuse.
  reader->AddChecks(NodeConfigErrors(*node));
  reader->AddChecks(SimConfigErrors(*sim));
}

}  // namespace pruning_sim
