# tracker_node parameters (loaded into the node's private namespace by launch/tracker_node.launch).
# Pixels: u = column, v = row; the centre of pixel (i, j) is (u, v) = (i, j), as in OpenCV.

# Backend: auto | klt | cotracker3. auto = cotracker3 when cotracker3/checkpoint is set,
# else klt (the published weights cannot be downloaded on every machine).
backend: auto
# Frames held so that a query picked on an earlier image is applied on that image [frames, >= 1].
# cotracker3 holds at least its window of 16 frames.
frame_buffer_size: 15
# Most live queries; one more is refused, naming this key [1, 256]. The stack follows one
# pruning point at a time; each klt query adds ~2 ms to a frame (640x480, one loaded 2-core
# machine: 16 queries ~47 ms, 256 ~560 ms a frame), so 16 leave room for several targets
# while a frame stays within about one and a half frame periods (1000 took over 1 s a frame).
max_queries: 16
# Publish /tracker/debug_image (point and statistics overlay) when someone subscribes.
publish_debug_image: true
# false: lockstep (the simulator; docs/architecture.md): every colour image is answered, in
# order. true: live, for a real camera: the image queue holds 1 (the newest image, not one
# 10 frames behind a slow backend), an image older than live_max_frame_age_s when the tracker
# gets to it is skipped, and each TrackedPoints says in frames_skipped how many images went
# unanswered since the previous one (docs/tracker.md, "Live mode").
live: false
# Live mode's budget [s, > 0]: the age (now - stamp) beyond which an image is not tracked. The
# servo holds on tracked points older than its safety/stale_timeout (0.1 s), so tracking an
# older image only delays the next useful one.
live_max_frame_age_s: 0.1

klt:
  # Lucas-Kanade window side [px], odd, >= 5. Small: on a 1-2.5 cm branch at 0.6 m (10-25 px
  # wide) a larger window takes in the background, whose parallax drags the point along.
  win_size: 7
  # Pyramid levels above the full image (0 = no pyramid) [0, 6].
  max_level: 2
  # LK iterations per level [>= 1] and convergence threshold [px, > 0].
  max_iterations: 30
  epsilon: 0.01
  # Forward-backward error above which the point is declared lost [px, > 0].
  fb_threshold_px: 1.0
  # Largest correction accepted from the LK against the query's own frame (drift removal) [px].
  anchor_max_jump_px: 2.0
  # Side of the appearance template kept from the query's frame [px], odd, >= 7.
  template_size: 15
  # Normalised cross-correlation with the template needed to stay visible [-1, 1].
  ncc_visible: 0.6
  # When the template's NCC falls below this while the point is tracked well (forward-backward
  # error < fb_threshold_px / 2) and it fell slowly (by at most 0.1 since the previous frame:
  # not an occluder), the key frame and template are renewed from the current frame: the
  # appearance changes as the camera approaches (2-3x zoom) and turns [ncc_visible, 1].
  ncc_refresh: 0.90
  # Normalised cross-correlation needed to re-acquire a lost point [ncc_visible, 1].
  ncc_reacquire: 0.8
  # Search region around the predicted position once lost: radius [px], growth per lost frame
  # [px/frame] and largest radius [px].
  search_radius_px: 12.0
  search_growth_px: 4.0
  max_search_radius_px: 150.0
  # Of several matches above ncc_reacquire the nearest to the prediction wins: each one's NCC
  # is lowered by this per search radius of distance (bark repeats along a branch) [0, 1].
  search_distance_penalty: 0.1
  # Largest change of image motion from one frame to the next [px, > 0]: an LK result farther
  # than this from the constant-velocity prediction is a jump (along the branch, to repeating
  # bark) and the point counts as lost (searched again from the prediction). The servo's image
  # motion changes by < 1.3 px per frame at 30 fps (measured on development seeds); 5 px leaves
  # room for a faster arm or a hand-held camera.
  max_motion_change_px: 5.0
  # Drift anchor (docs/tracker.md): true = LK from a reference frame zoomed by the point's
  # tracked scale (the query's frame, renewed once the zoom reaches reanchor_scale); false =
  # LK from the key frame (renewed with the template, every ~10 % of zoom; drift adds up).
  scale_anchor: true
  # Scale tried either side of the last one at every frame (x (1 +/- scale_step)) [0.005, 0.1].
  scale_step: 0.02
  # Zoom (or 1 / zoom) of the reference frame at which this frame becomes the reference (1, 4].
  reanchor_scale: 1.5
  # Smoothing of the velocity used to predict a lost point, in [0, 1) (0 = last motion only).
  velocity_smoothing: 0.5
  # Support points (docs/tracker.md, "Thin straight branches"). On a straight branch with
  # streaked bark the point's own window cannot tell motion along the branch (the aperture
  # problem) and slides; corners around it can. Up to support_points corners [0, 100] (0 = off)
  # within support_radius_px of the point (outside its window), at least
  # support_min_distance_px apart, each well conditioned itself (smaller over larger
  # eigenvalue of its structure tensor >= support_corner_ratio, (0, 1]), are tracked with it;
  # a zoom-and-shift fit of their motion (outliers beyond support_outlier_px dropped: corners at
  # another depth) predicts the point's.
  support_points: 12
  support_radius_px: 100.0
  support_min_distance_px: 6.0
  support_corner_ratio: 0.3
  support_outlier_px: 1.0
  # The prediction corrects the estimate along the point's ill-conditioned direction only, when
  # the point's own ratio is below aperture_ratio [0, 1] (the more, the lower it is), and only
  # when it agrees with the estimate across that direction (where the point's own LK is
  # reliable) within support_agreement_px [px, > 0]: otherwise the corners move otherwise than
  # the branch (another depth) and say nothing about it.
  aperture_ratio: 0.3
  support_agreement_px: 0.2
  # Support at another depth (docs/tracker.md, "Support at another depth"): corners on a
  # nearer or farther trunk move more or less than the point (parallax), along the branch as
  # across it, and the correction above then slides the point along its branch. Off by
  # default (the README's campaigns ran without it); the tracker profile support_depth turns
  # it on. With support_parallax_memory > 0 [frames], the support's motion across the branch
  # is compared with the point's own (which LK measures well) over about that many frames
  # (decayed sums of own * (theirs - own) and own^2, the second plus
  # support_parallax_prior_px2 [px^2, > 0]: little motion across proves nothing); when the
  # support moves by more than support_parallax_max (a fraction, > 0) more or less than the
  # point, it is not used for the correction.
  support_parallax_memory: 0
  support_parallax_prior_px2: 1.0
  support_parallax_max: 0.05
  # Where that check refuses the support, with along_anchor_contrast > 0 [NCC, (0, 2]; needs
  # support_parallax_memory > 0], the drift anchor's reference is compared with this frame as
  # a strip along the branch (2 along_anchor_half_length_px + 1 px long [>= 1],
  # 2 along_anchor_half_width_px + 1 wide [>= 0]) at up to 2 along_anchor_search_px [>= 1]
  # along it; when the best offset within along_anchor_search_px beats the match
  # along_anchor_search_px either side of it by along_anchor_contrast (knots and side shoots
  # along the branch pin the point), the point goes there; else it keeps its own estimate.
  along_anchor_contrast: 0.0
  along_anchor_half_length_px: 20
  along_anchor_half_width_px: 4
  along_anchor_search_px: 3
  # A turning camera (the servo's cut orientation rolls it, docs/tracker.md "A turning
  # camera"): with follow_turns, when the support points say the image turned about the point
  # by more than turn_deadband [rad, >= 0] in a frame, their motion is fitted as a turn, zoom
  # and shift, and the drift anchor's reference is turned with it. Off by default: a camera
  # that keeps its orientation gains nothing from it, and the noise of support points near the
  # point passes the deadband in some frames (8 of 40 trials of seeds 1000 moved by up to
  # 0.14 mm). pruning.launch turns it on with servo_profile:=cut_orientation.
  follow_turns: false
  turn_deadband: 0.003

cotracker3:
  # scaled_online.pth (plain state dict, loaded strictly with weights_only=True). Empty = the
  # torch hub cache (~/.cache/torch/hub/checkpoints/scaled_online.pth). Never downloaded.
  checkpoint: ""
  # auto | cpu | cuda | cuda:N (auto = cuda when available).
  device: auto
  # torch CPU threads (0 = every usable core).
  num_threads: 0
  # Internal resolution [height, width] px, multiples of 32 (the published model: 384x512).
  model_resolution: [384, 512]
  # Refinement iterations per window [1, 12] (the published predictor uses 6).
  iters: 6
  # false: refine every 8 frames as published (fresh estimates on those frames only);
  # true: refine the latest 16-frame window at every frame (a fresh estimate every frame).
  per_frame: false
  # Encode each frame once and cache its features (same output, half the encoder work).
  cache_features: true
  # visible = sigmoid(vis) * sigmoid(conf) > this threshold [0, 1].
  visibility_threshold: 0.6
  # Support points tracked with each query and not reported: a local grid of g x g points
  # spanning support_grid_span_px [px] around it (0 = off, else [2, 16]) and a global grid of
  # G x G points over the image (0 = off, else [2, 10]).
  support_grid_size: 0
  support_grid_span_px: 50.0
  global_grid_size: 0
  # float32 (the published network) | bfloat16: the encoder under bfloat16 autocast, its
  # features and the refinement in float32. An approximation (tracks ~0.05 px from float32 on
  # random weights; check it on your data with pruning_eval's replay_tracker), ~2.5x faster
  # encoding where the hardware has bfloat16 units (CPU flags avx512_bf16 or amx_bf16 in
  # /proc/cpuinfo, Arm bf16; CUDA Ampere+). Refused at start elsewhere: there it is emulated
  # (57x slower than float32 on an AVX2-only AMD EPYC).
  encoder_precision: float32
  # false (as published): the first refinement waits until the window holds 16 frames (frames
  # 0-15 of the stream); true: the first 8 frames are refined as a window padded with the last
  # frame, so a query that arrives on frames 0-6 gets its first fresh estimate on frame 7
  # instead of 15 (8 frames, 0.27 s at 30 fps, sooner). The tracks then differ from the
  # published predictor's (2.1 px and 17 % of the visibility flags on a random network);
  # nothing tells which is better. Queries that arrive later are not affected. With per_frame
  # the same holds at every frame: fresh from the frame after the query's instead of frame 15.
  early_first_window: false
