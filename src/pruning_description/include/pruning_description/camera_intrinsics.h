// Pinhole intrinsics of the colour camera: the one type the simulator renders with and the servo
// reads from camera_info (no distortion: the D435 colour stream is rectified). Pixel convention:
// docs/interfaces.md, "Conventions".
#ifndef PRUNING_DESCRIPTION_CAMERA_INTRINSICS_H_
#define PRUNING_DESCRIPTION_CAMERA_INTRINSICS_H_

namespace pruning_description {

// Zero until filled in: a default-constructed camera is not Valid(), so a servo that has not
// seen camera_info yet cannot use one by mistake.
struct CameraIntrinsics {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;  // [px]
  int width = 0, height = 0;                      // [px]
  bool Valid() const { return fx > 0.0 && fy > 0.0 && width > 0 && height > 0; }
};

// The simulated D435 colour camera at 640x480 (config/d435_640x480.yaml holds the same values).
inline CameraIntrinsics D435Intrinsics640x480() {
  CameraIntrinsics camera;
  camera.fx = 615.0;
  camera.fy = 615.0;
  camera.cx = 320.0;
  camera.cy = 240.0;
  camera.width = 640;
  camera.height = 480;
  return camera;
}

}  // namespace pruning_description

#endif  // PRUNING_DESCRIPTION_CAMERA_INTRINSICS_H_
