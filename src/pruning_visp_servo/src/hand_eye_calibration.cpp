#include "pruning_visp_servo/hand_eye_calibration.h"

#include <algorithm>
#include <cmath>

#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/vision/vpHandEyeCalibration.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "pruning_visp_servo/visp_eigen.h"

namespace pruning_visp_servo {

std::optional<Eigen::Isometry3d> DetectChessboard(const std::vector<uint8_t>& rgb,
                                                  const CameraIntrinsics& intrinsics,
                                                  const ChessboardSpec& board) {
  if (!intrinsics.Valid() ||
      rgb.size() != static_cast<size_t>(intrinsics.width) * intrinsics.height * 3) {
    return std::nullopt;
  }
  const cv::Mat colour(intrinsics.height, intrinsics.width, CV_8UC3,
                       const_cast<uint8_t*>(rgb.data()));
  cv::Mat gray;
  cv::cvtColor(colour, gray, cv::COLOR_RGB2GRAY);
  const cv::Size pattern(board.inner_columns, board.inner_rows);
  std::vector<cv::Point2f> corners;
  if (!cv::findChessboardCorners(gray, pattern, corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    return std::nullopt;
  }
  cv::cornerSubPix(gray, corners, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
  std::vector<cv::Point3f> object;
  for (int row = 0; row < board.inner_rows; ++row) {
    for (int column = 0; column < board.inner_columns; ++column) {
      object.emplace_back(static_cast<float>(column * board.square),
                          static_cast<float>(row * board.square), 0.0f);
    }
  }
  const cv::Mat K = (cv::Mat_<double>(3, 3) << intrinsics.fx, 0, intrinsics.cx, 0, intrinsics.fy,
                     intrinsics.cy, 0, 0, 1);
  cv::Mat rvec, tvec;
  if (!cv::solvePnP(object, corners, K, cv::Mat(), rvec, tvec, false, cv::SOLVEPNP_ITERATIVE))
    return std::nullopt;
  cv::Mat rotation;
  cv::Rodrigues(rvec, rotation);
  Eigen::Isometry3d cMo = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) cMo.linear()(i, j) = rotation.at<double>(i, j);
    cMo.translation()[i] = tvec.at<double>(i);
  }
  return cMo;
}

HandEyeResult CalibrateHandEye(const std::vector<Eigen::Isometry3d>& rMe,
                               const std::vector<Eigen::Isometry3d>& cMo) {
  HandEyeResult result;
  if (rMe.size() != cMo.size() || rMe.size() < 3) {
    result.message =
        "hand-eye calibration needs 3 views or more (end effector and board poses in pairs)";
    return result;
  }
  std::vector<vpHomogeneousMatrix> visp_rMe, visp_cMo;
  for (size_t k = 0; k < rMe.size(); ++k) {
    visp_rMe.push_back(ToVisp(rMe[k]));
    visp_cMo.push_back(ToVisp(cMo[k]));
  }
  vpHomogeneousMatrix eMc;
  if (vpHandEyeCalibration::calibrate(visp_cMo, visp_rMe, eMc) != 0) {
    result.message =
        "vpHandEyeCalibration failed: the views must be rotated about two axes or more";
    return result;
  }
  result.eMc = FromVisp(eMc);
  // The board is still: its pose in the base from every view must agree.
  std::vector<Eigen::Isometry3d> rMo;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < rMe.size(); ++k) {
    rMo.push_back(rMe[k] * result.eMc * cMo[k]);
    mean += rMo.back().translation() / static_cast<double>(rMe.size());
  }
  for (const Eigen::Isometry3d& pose : rMo) {
    result.board_spread_translation =
        std::max(result.board_spread_translation, (pose.translation() - mean).norm());
    result.board_spread_rotation =
        std::max(result.board_spread_rotation,
                 Eigen::AngleAxisd(rMo.front().linear().transpose() * pose.linear()).angle());
  }
  result.ok = true;
  result.message = "calibrated from " + std::to_string(rMe.size()) + " views";
  return result;
}

void ReadHandEyeCalibrationParams(pruning_description::ParamReader* r,
                                  HandEyeCalibrationParams* c) {
  r->Get("board/inner_columns", &c->board.inner_columns);
  r->Get("board/inner_rows", &c->board.inner_rows);
  r->Get("board/square", &c->board.square);
  r->Get("frames/base", &c->base_frame);
  r->Get("frames/tool", &c->tool_frame);
  r->Get("output", &c->output);
  r->Get("min_views", &c->min_views);
  r->RefuseUnknownKeys();
  pruning_description::ParamChecks check;
  check.Check(c->board.inner_columns >= 3, "board/inner_columns", "must be >= 3",
              c->board.inner_columns);
  check.Check(c->board.inner_rows >= 3, "board/inner_rows", "must be >= 3", c->board.inner_rows);
  check.Rule(c->board.inner_columns != c->board.inner_rows, "board/inner_rows",
             "must differ from board/inner_columns (a square board has no orientation)");
  check.Check(c->board.square > 0.0 && c->board.square < 0.5, "board/square",
              "must be in (0, 0.5) m", c->board.square);
  check.Check(!c->output.empty() && c->output[0] == '/', "output", "must be an absolute path",
              "'" + c->output + "'");
  check.Check(c->min_views >= 3, "min_views", "must be >= 3", c->min_views);
  r->AddChecks(check.errors());
}

}  // namespace pruning_visp_servo
