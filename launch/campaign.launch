<launch>
  <!-- The headless evaluation campaign (docs/evaluation.md): N trials, one bag each, then the report,
       all under results/<run>/. Ends when the trial manager ends. A campaign started again
       with the same run_dir resumes after its last finished trial. -->
  <arg name="run_dir" doc="results folder of this run, e.g. $(env PWD)/results/my_run"/>
  <arg name="trials" default="40" doc="number of trials"/>
  <arg name="only_trials" default="[]" doc="run only these trial indices, e.g. [17,30]; [] = all"/>
  <arg name="shard" default="" doc="i/n: run only shard i of n of the trials (round robin; run_campaign.sh gives it its own folder and port); empty = all"/>
  <arg name="base_seed" default="1000" doc="trial i uses world seed base_seed + i"/>
  <arg name="control_law" default="ibvs" doc="paper | ibvs"/>
  <arg name="align_before_approach" default="" doc="servo: centre the target before advancing (true; false: as the paper's law); empty = the servo config's (true) or its profile's"/>
  <arg name="scenario" default="" doc="simulator: a scenario of pruning_sim/config/scenarios/ (wind_1cm_05hz, ...); empty = the still orchard"/>
  <arg name="servo_profile" default="" doc="servo: a profile of pruning_visp_servo/config/profiles/ loaded over its config, e.g. paper_reproduction (with control_law:=paper); empty = none"/>
  <arg name="tracker_backend" default="klt" doc="klt | cotracker3 | auto"/>
  <arg name="tracker_profile" default="" doc="tracker: a profile of cotracker_ros/config/profiles/ loaded over its config, e.g. support_depth; empty = none"/>
  <arg name="checkpoint" default="" doc="path of CoTracker3's scaled_online.pth"/>
  <arg name="mode" default="lockstep" doc="lockstep | realtime"/>
  <arg name="lockstep_timeout" default="10.0" doc="simulator: wall-clock wait for the servo's answer to a frame [s]; a run in which one ran out is run again (lockstep_retries)"/>
  <arg name="lockstep_retries" default="2" doc="reruns of a trial whose lockstep missed a frame, then it is kept without figures"/>
  <arg name="camera_latency" default="" doc="simulator: camera capture to publish [s]; empty = pruning_sim.yaml's (0.066, a D435)"/>
  <arg name="trial_timeout" default="30.0" doc="[s, simulated] a run not ended by then is a TIMEOUT (slow profiles need more)"/>
  <arg name="speed_scaling" default="" doc="simulator: initial speed scaling factor [0, 1]; empty = pruning_sim.yaml's (1.0)"/>
  <arg name="cuts_per_tree" default="0" doc="> 0: trial i is tree i, cut up to this many times, cut by cut, with its tree report (docs/evaluation.md, 'Several cuts'); 0 = one cut per trial"/>
  <arg name="selection_only" default="false" doc="only choose each trial's world and target and write them to results/run/selection.csv, in seconds per trial (no run, no bags, no report)"/>
  <arg name="full_previews" default="false" doc="keep every colour frame at full size in the bags, for replay_tracker (large bags); false = small previews"/>
  <arg name="tracker_host" default="" doc="run the tracker on this machine (a GPU host) over SSH; needs PRUNING_NETWORK=host and ROS_IP (docs/network.md, 'The tracker on another machine'); empty = here"/>

  <include file="$(dirname)/pruning.launch">
    <arg name="control_law" value="$(arg control_law)"/>
    <arg name="align_before_approach" value="$(arg align_before_approach)"/>
    <arg name="servo_profile" value="$(arg servo_profile)"/>
    <arg name="scenario" value="$(arg scenario)"/>
    <arg name="tracker_backend" value="$(arg tracker_backend)"/>
    <arg name="tracker_profile" value="$(arg tracker_profile)"/>
    <arg name="checkpoint" value="$(arg checkpoint)"/>
    <arg name="seed" value="$(arg base_seed)"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="lockstep_timeout" value="$(arg lockstep_timeout)"/>
    <arg name="respawn_tracker" value="true"/>
    <arg name="camera_latency" value="$(arg camera_latency)"/>
    <arg name="speed_scaling" value="$(arg speed_scaling)"/>
    <arg name="tracker_host" value="$(arg tracker_host)"/>
  </include>

  <include file="$(find pruning_eval)/launch/trial_manager.launch">
    <arg name="run_dir" value="$(arg run_dir)"/>
    <arg name="trials" value="$(arg trials)"/>
    <arg name="only_trials" value="$(arg only_trials)"/>
    <arg name="shard" value="$(arg shard)"/>
    <arg name="base_seed" value="$(arg base_seed)"/>
    <arg name="control_law" value="$(arg control_law)"/>
    <arg name="tracker_backend" value="$(arg tracker_backend)"/>
    <arg name="trial_timeout" value="$(arg trial_timeout)"/>
    <arg name="lockstep_retries" value="$(arg lockstep_retries)"/>
    <arg name="cuts_per_tree" value="$(arg cuts_per_tree)"/>
    <arg name="selection_only" value="$(arg selection_only)"/>
    <arg name="full_previews" value="$(arg full_previews)"/>
    <arg name="required" value="true"/>
  </include>
</launch>
