<launch>
  <!-- The trial manager (docs/evaluation.md) against a running pipeline (launch/pruning.launch). -->
  <arg name="run_dir" doc="results folder of this run (bags, trial results, report)"/>
  <arg name="trials" default="40" doc="number of trials"/>
  <arg name="only_trials" default="[]" doc="run only these trial indices, e.g. [17,30]; [] = all"/>
  <arg name="shard" default="" doc="i/n: run only shard i of n of those trials (round robin); empty = all"/>
  <arg name="base_seed" default="1000" doc="trial i uses world seed base_seed + i"/>
  <arg name="control_law" default="" doc="paper | ibvs, sent with /servo/start; empty = the servo's own"/>
  <arg name="tracker_backend" default="klt" doc="recorded in the results (the tracker node decides)"/>
  <arg name="trial_timeout" default="30.0" doc="[s, simulated] a run not ended by then is a TIMEOUT"/>
  <arg name="lockstep_retries" default="2" doc="runs again a trial whose lockstep missed a frame, this many times"/>
  <arg name="analyse_at_end" default="true" doc="write the report when the last trial is done"/>
  <arg name="cuts_per_tree" default="0" doc="> 0: trial i is tree i, cut up to this many times (docs/evaluation.md, 'Several cuts'); 0 = one cut per trial"/>
  <arg name="selection_only" default="false" doc="only choose each trial's world and target and write them to run_dir/selection.csv (no run)"/>
  <arg name="full_previews" default="false" doc="keep every colour frame at full size (JPEG quality 98) in the bags, for replay_tracker (about 1.5 MB a frame: 30 MB a trial); false = trial_manager.yaml's previews"/>
  <arg name="required" default="false" doc="end the whole launch when the trial manager ends"/>

  <node pkg="pruning_eval" type="trial_manager" name="trial_manager" output="screen"
        required="$(arg required)">
    <rosparam command="load" file="$(find pruning_eval)/config/trial_manager.yaml"/>
    <param name="run_dir" value="$(arg run_dir)"/>
    <param name="trials" value="$(arg trials)"/>
    <rosparam param="only_trials" subst_value="true">$(arg only_trials)</rosparam>
    <param name="shard" type="str" value="$(arg shard)"/>
    <param name="base_seed" value="$(arg base_seed)"/>
    <param name="control_law" value="$(arg control_law)"/>
    <param name="tracker_backend" value="$(arg tracker_backend)"/>
    <param name="trial_timeout" value="$(arg trial_timeout)"/>
    <param name="lockstep_retries" value="$(arg lockstep_retries)"/>
    <param name="analyse_at_end" value="$(arg analyse_at_end)"/>
    <param name="cuts_per_tree" value="$(arg cuts_per_tree)"/>
    <param name="selection_only" value="$(arg selection_only)"/>
    <param name="preview_every" value="1" if="$(arg full_previews)"/>
    <param name="preview_scale" value="1.0" if="$(arg full_previews)"/>
    <param name="jpeg_quality" value="98" if="$(arg full_previews)"/>
  </node>
</launch>
