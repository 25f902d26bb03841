"""Evaluation of the pruning stack: metrics, target selection, bag analysis and reports.

Everything here but the trial manager node is usable without a ROS master: the bag reader
uses the rosbag and tf2 Python libraries offline.
"""
