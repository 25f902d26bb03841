// Hand-eye calibration of the flange camera (eye-in-hand) with a chessboard: where the camera
// sits on tool0. ROS-free: OpenCV finds the board, ViSP solves AX = XB
// (vpHandEyeCalibration). docs/hand_eye_calibration.md says how to use it on a robot.
#ifndef PRUNING_VISP_SERVO_HAND_EYE_CALIBRATION_H_
#define PRUNING_VISP_SERVO_HAND_EYE_CALIBRATION_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "pruning_description/param_reader.h"
#include "pruning_visp_servo/control_law.h"

namespace pruning_visp_servo {

// A chessboard of (inner_columns + 1) x (inner_rows + 1) squares. Its frame o: origin at the
// first inner corner, x along a row of corners, y along a column, z into the board.
struct ChessboardSpec {
  int inner_columns = 7;
  int inner_rows = 5;
  double square = 0.03;  // [m]
};

// cMo, the board in the camera frame (camera_color_optical_frame: x right, y down, z forward),
// from an rgb8 image; nullopt when the board is not found whole.
std::optional<Eigen::Isometry3d> DetectChessboard(const std::vector<uint8_t>& rgb,
                                                  const CameraIntrinsics& intrinsics,
                                                  const ChessboardSpec& board);

struct HandEyeResult {
  bool ok = false;
  std::string message;
  Eigen::Isometry3d eMc = Eigen::Isometry3d::Identity();  // the camera in the end effector
  // Spread of the board's pose in the robot base over the views, rMe eMc cMo (the board does
  // not move, so 0 for perfect data): largest deviation from its mean [m] and [rad].
  double board_spread_translation = 0.0;
  double board_spread_rotation = 0.0;
};

// rMe: the end effector (tool0) in the robot base, cMo: the board in the camera, one pair per
// view. Needs 3 views or more, rotated about at least two different axes.
HandEyeResult CalibrateHandEye(const std::vector<Eigen::Isometry3d>& rMe,
                               const std::vector<Eigen::Isometry3d>& cMo);

// Everything the calibration node reads from its ~parameters (config/hand_eye_calibration.yaml).
struct HandEyeCalibrationParams {
  ChessboardSpec board;                  // board/inner_columns, board/inner_rows, board/square
  std::string base_frame = "base_link";  // frames/base
  std::string tool_frame = "tool0";      // frames/tool
  std::string output;                    // output: absolute path of the YAML ~solve writes
  int min_views = 8;                     // min_views
};

// The file the calibration node's parameters come from, named in every message.
constexpr char kHandEyeConfigFile[] = "hand_eye_calibration.yaml";

// Reads every key of hand_eye_calibration.yaml from the reader's tree into params (absent keys
// keep the defaults above), refuses unknown keys and checks the values: the reader then holds
// every problem, each as "~key (hand_eye_calibration.yaml): rule, got value".
void ReadHandEyeCalibrationParams(pruning_description::ParamReader* reader,
                                  HandEyeCalibrationParams* params);

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_HAND_EYE_CALIBRATION_H_
