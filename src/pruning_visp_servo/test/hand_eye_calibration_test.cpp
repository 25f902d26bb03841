// Hand-eye calibration (hand_eye_calibration.h) in the simulator: the arm of the URDF, the
// camera rendered through EGL, a chessboard standing in front of it. The mount it recovers
// must be the URDF's tool0 -> camera_color_optical_frame within 1 mm and 0.1 degree.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "pruning_description/yaml_params.h"
#include "pruning_sim/arm_model.h"
#include "pruning_sim/mesh.h"
#include "pruning_sim/renderer.h"
#include "pruning_sim/simulator.h"
#include "pruning_visp_servo/fast_ik_solver.h"
#include "pruning_visp_servo/hand_eye_calibration.h"
#include "pruning_visp_servo/ik_types.h"

namespace pruning_visp_servo {
namespace {

// rgb8 at 2 width x 2 height -> width x height, each pixel the mean of its 2 x 2 block.
std::vector<uint8_t> Downsample2x2(const std::vector<uint8_t>& large, int width, int height) {
  std::vector<uint8_t> small(static_cast<size_t>(width) * height * 3);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      for (int c = 0; c < 3; ++c) {
        int sum = 0;
        for (int dv = 0; dv < 2; ++dv) {
          for (int du = 0; du < 2; ++du)
            sum += large[((2 * v + dv) * 2 * width + 2 * u + du) * 3 + c];
        }
        small[(v * width + u) * 3 + c] = static_cast<uint8_t>((sum + 2) / 4);
      }
    }
  }
  return small;
}

TEST(HandEyeCalibrationTest, RecoversTheCameraMountFromRenderedChessboardViews) {
  const pruning_sim::ArmModel arm(pruning_description::ReadFile(PRUNING_URDF_PATH));
  // The camera is rendered at twice the resolution and averaged 2 x 2, the antialiasing a real
  // lens gives: without it, staircase edges move the corners by up to 0.2 px.
  pruning_sim::RendererOptions options;
  const CameraIntrinsics d435 = options.camera;
  options.camera.width = 2 * d435.width;
  options.camera.height = 2 * d435.height;
  options.camera.fx = 2 * d435.fx;
  options.camera.fy = 2 * d435.fy;
  options.camera.cx = 2 * d435.cx + 0.5;  // pixel centres: small u covers large 2u, 2u + 1
  options.camera.cy = 2 * d435.cy + 0.5;
  pruning_sim::Renderer renderer(options);
  const ChessboardSpec board;
  // 0.45 m ahead of the start pose's camera, centred on its optical axis, square to it.
  const Eigen::VectorXd q0 = pruning_sim::DefaultStartPose();
  const Eigen::Isometry3d wMc0 = arm.LinkPose("camera_color_optical_frame", q0);
  Eigen::Isometry3d c0Mo = Eigen::Isometry3d::Identity();
  c0Mo.translation() << -0.5 * (board.inner_columns - 1) * board.square,
      -0.5 * (board.inner_rows - 1) * board.square, 0.45;
  const Eigen::Isometry3d wMo = wMc0 * c0Mo;
  pruning_sim::Mesh mesh;  // the board's frame is the one hand_eye_calibration.h defines
  pruning_sim::AppendChessboard(board.inner_columns, board.inner_rows, board.square, &mesh);
  renderer.SetModelPose(renderer.AddMesh(mesh), wMo);

  const CameraIntrinsics intrinsics = d435;
  // 24 views as a person would take them: the camera on a sphere around the board's centre,
  // tilted by up to 20 degrees about two axes and rolled by up to 30 degrees about its optical
  // axis (the rotations the calibration needs), always looking at the board's centre; the arm
  // gets there by the closed-form IK.
  const auto chain =
      ArmKinematics::FromUrdfFile(PRUNING_URDF_PATH, "base_link", "camera_color_optical_frame");
  FastIkSolver ik(chain, FastIkOptions());
  const Eigen::Isometry3d wMb = arm.LinkPose("base_link", q0);
  const Eigen::Vector3d centre =
      wMo * Eigen::Vector3d(0.5 * (board.inner_columns - 1) * board.square,
                            0.5 * (board.inner_rows - 1) * board.square, 0.0);
  std::vector<Eigen::VectorXd> views;
  for (int k = 0; k < 24; ++k) {
    const double a = 2.0 * M_PI * k / 24.0;
    const Eigen::Matrix3d tilt =
        (Eigen::AngleAxisd(0.35 * std::cos(a), Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(0.35 * std::sin(a), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(0.5 * std::sin(2 * a + 0.5), Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
    Eigen::Isometry3d wMc = Eigen::Isometry3d::Identity();
    wMc.linear() = wMc0.linear() * tilt;
    wMc.translation() = centre - (0.42 + 0.04 * std::sin(3 * a)) * wMc.linear().col(2);
    const IkResult solution = ik.Solve(wMb.inverse() * wMc, q0);
    ASSERT_TRUE(solution.ok()) << "view " << k << " unreachable";
    views.push_back(solution.q);
  }
  std::vector<Eigen::Isometry3d> rMe, cMo;
  pruning_sim::RenderOutput out;
  for (const Eigen::VectorXd& q : views) {
    const Eigen::Isometry3d wMc = arm.LinkPose("camera_color_optical_frame", q);
    renderer.Render(wMc, &out);
    const auto detected =
        DetectChessboard(Downsample2x2(out.rgb, d435.width, d435.height), intrinsics, board);
    ASSERT_TRUE(detected.has_value()) << "board not found in a view";
    // The detection against the rendered truth.
    const Eigen::Isometry3d truth = wMc.inverse() * wMo;
    EXPECT_LT((detected->translation() - truth.translation()).norm(), 1e-3);
    EXPECT_LT(Eigen::AngleAxisd(truth.linear().transpose() * detected->linear()).angle(),
              0.5 * M_PI / 180.0);
    rMe.push_back(arm.LinkPose("base_link", q).inverse() * arm.LinkPose("tool0", q));
    cMo.push_back(*detected);
  }
  const HandEyeResult result = CalibrateHandEye(rMe, cMo);
  ASSERT_TRUE(result.ok) << result.message;
  const Eigen::Isometry3d eMc_truth = arm.LinkPose("tool0", q0).inverse() * wMc0;
  const double position_error = (result.eMc.translation() - eMc_truth.translation()).norm();
  const double angle_error =
      Eigen::AngleAxisd(eMc_truth.linear().transpose() * result.eMc.linear()).angle();
  std::printf("hand-eye: %zu views, mount error %.3f mm, %.4f deg, board spread %.3f mm\n",
              rMe.size(), 1e3 * position_error, angle_error * 180.0 / M_PI,
              1e3 * result.board_spread_translation);
  EXPECT_LT(position_error, 1e-3);
  EXPECT_LT(angle_error, 0.1 * M_PI / 180.0);
  EXPECT_LT(result.board_spread_translation, 2e-3);
}

TEST(HandEyeCalibrationTest, TooFewViewsOrNoBoardAreRefused) {
  EXPECT_FALSE(
      CalibrateHandEye({Eigen::Isometry3d::Identity()}, {Eigen::Isometry3d::Identity()}).ok);
  const CameraIntrinsics intrinsics = pruning_description::D435Intrinsics640x480();
  const std::vector<uint8_t> grey(640 * 480 * 3, 128);
  EXPECT_FALSE(DetectChessboard(grey, intrinsics, ChessboardSpec()).has_value());
  EXPECT_FALSE(
      DetectChessboard(std::vector<uint8_t>(10), intrinsics, ChessboardSpec()).has_value());
}

TEST(HandEyeCalibrationTest, TheShippedYamlHoldsTheCodeDefaultsAndBadValuesAreAllNamed) {
  XmlRpc::XmlRpcValue tree = pruning_description::LoadYamlParams(
      std::string(PRUNING_SERVO_CONFIG_DIR) + "/hand_eye_calibration.yaml");
  tree["output"] = std::string("/tmp/eMc.yaml");  // as launch/hand_eye_calibration.launch sets it
  pruning_description::ParamReader reader(tree, kHandEyeConfigFile);
  HandEyeCalibrationParams params;
  ReadHandEyeCalibrationParams(&reader, &params);
  EXPECT_TRUE(reader.errors().empty()) << reader.errors().front();
  EXPECT_EQ(reader.differing_defaults(), std::vector<std::string>{"output"});

  tree["board"]["inner_rows"] = 7;
  tree["min_view"] = 3;
  tree["output"] = std::string("eMc.yaml");
  pruning_description::ParamReader bad(tree, kHandEyeConfigFile);
  ReadHandEyeCalibrationParams(&bad, &params);
  const std::vector<std::string> expected = {
      "~min_view (hand_eye_calibration.yaml): unknown parameter (misspelt?)",
      "~board/inner_rows (hand_eye_calibration.yaml): must differ from board/inner_columns (a "
      "square board has no orientation)",
      "~output (hand_eye_calibration.yaml): must be an absolute path, got 'eMc.yaml'",
  };
  EXPECT_EQ(bad.errors(), expected);
}

}  // namespace
}  // namespace pruning_visp_servo
