# Trial manager (pruning_eval/nodes/trial_manager): the evaluation protocol of docs/evaluation.md.
# run_dir is set by launch/campaign.launch (results/<run>).
trials: 40                 # number of trials in the campaign
only_trials: []            # run only these trial indices (e.g. [17, 30] to rerun two); [] = all
shard: ""                  # "i/n": of those, only the i-th, (i+n)-th, ... (shard i of n; run_campaign.sh
                           # gives each shard its own folder and master port); "" = all
base_seed: 1000            # trial i resets the simulator with world seed base_seed + i ...
seed_attempts: 5           # ... or, without an eligible target there, with that world's own fallback seeds
                           # 2^31 + 16 (base_seed + i) + k, k = 1..seed_attempts-1 (at most 16 in all)
control_law: ""            # paper | ibvs, sent with /servo/start; "" = the servo's configured law
tracker_backend: klt       # recorded in the results only (the tracker node's own parameter decides)
trial_timeout: 30.0        # [s, simulated] a run not ended by then is a TIMEOUT (a good run: 7-13 s)
wall_timeout: 300.0        # [s, wall clock] guard against a stalled pipeline
lockstep_retries: 2        # a run in which some frame went on without the servo's answer (the
                           # simulator's lockstep_timeout ran out: a loaded machine) is not the
                           # deterministic run: it is run again up to this many times, then kept
                           # without figures (the report skips its bag, docs/evaluation.md)
settle_frames: 3           # frames the simulator publishes after a reset before it pauses for the
                           # listing, the query and the servo's start (then /sim/resume)
trial_epoch: 1000.0        # [s, simulated] trial i's run starts at trial_epoch * (i + 1) (the clock jumps
                           # forward): every trial runs on the same numbers whenever it runs, so reruns
                           # are bit-identical; 0 = no jump (longer than any trial, selection included)
lost_grace: 2.0            # [s, simulated] LOST for longer than this ends the trial as LOST
rest_speed: 0.002          # [rad/s] after REACHED the arm is at rest when every |joint velocity| is
rest_frames: 5             # below rest_speed for rest_frames frames in a row: E_pos is taken there
rest_timeout: 3.0          # [s, simulated] not at rest this long after REACHED: the trial is a TIMEOUT
preview_every: 3           # keep every Nth colour frame in the bag ...
preview_scale: 0.5         # ... downscaled by this factor (0, 1] ...
jpeg_quality: 80           # ... as JPEG of this quality [1, 100]
shoulder_position: [0.0, 0.0, 0.9925]  # [m, world] UR5e shoulder: base_link 0.83 m + d1 0.1625 m
min_reach: 0.35            # [m] targets nearer to the shoulder than this are not used
max_reach: 1.0             # [m] nor farther (UR5e reach 0.85 m plus the shear ahead of tool0)
analyse_at_end: true       # write results/<run>/report when the last trial is done
selection_only: false      # true: only choose each trial's world and target, write them to
                           # results/<run>/selection.csv (no run, no bags, no report)
view_attempts: 6           # start views tried per trial (seeded jitter of the start pose) ...
good_enough_px: 60.0       # ... until a target lies this close to the trial's image cell [px]
start_pose_jitter:         # uniform jitter of the simulator's start pose, half range [rad]:
  shoulder_pan_joint: 0.25 # turns the view left/right (0.25 rad ~ 150 px)
  wrist_1_joint: 0.18      # tilts it up/down
  wrist_2_joint: 0.08      # pans the camera on the wrist
selection:                 # target choice over the image (docs/evaluation.md)
  min_offset_px: 50.0      # [px] from the image centre, at least
  max_offset_px: 350.0     # [px] at most
  border_px: 20.0          # [px] keep targets this far inside the image edges
# Several cuts per tree (docs/evaluation.md, "Several cuts")
cuts_per_tree: 0           # > 0: trial i is tree i (the tree the start view faces), cut up to this many
                           # times in one world, cut by cut; 0 = one cut per trial (the paper's campaign)
cut_epoch: 100.0           # [s, simulated] cut k of tree i starts at trial_epoch (i + 1) + (k + 1) cut_epoch,
                           # its retreat half a cut_epoch later: each on a clock of its own (no reruns)
retreat_joint_speed: 0.6   # [rad/s] every joint's speed along the retreat (the approach's path backwards)
retreat_timeout: 20.0      # [s, simulated] the arm must be back at the view pose this long after the retreat starts
