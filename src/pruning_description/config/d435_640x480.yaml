# Intel RealSense D435 colour stream at 640x480 (a centre crop of the 16:9 sensor) and
# the depth model the simulator applies. The aligned depth shares these intrinsics.
image_width: 640           # [px]
image_height: 480          # [px]
fx: 615.0                  # focal length [px]; HFOV = 2 atan(320/615) = 55.0 deg
fy: 615.0                  # [px]
cx: 320.0                  # principal point [px]
cy: 240.0                  # [px]
distortion_model: plumb_bob
distortion: [0.0, 0.0, 0.0, 0.0, 0.0]   # the simulated camera is distortion-free
frame_rate: 30.0           # [Hz]
depth:
  min_z: 0.17              # closest valid depth at 640x480 [m]; nearer pixels read 0
  max_z: 10.0              # farthest valid depth [m]; farther pixels read 0
  baseline: 0.050          # stereo baseline [m]
  subpixel: 0.08           # disparity RMS [px]; RMS depth error = z^2 * subpixel / (fx * baseline)
  noise_factor: 3.0        # real noise is 3-5x the stereo theory at short range
  depth_unit: 0.001        # one 16UC1 count [m] (realsense2_camera publishes millimetres)
