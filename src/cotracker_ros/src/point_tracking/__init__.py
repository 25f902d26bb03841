"""point_tracking: ROS-free point trackers behind one interface (see interface.PointTracker).

Backends: klt (klt.KltTracker, BSD-3-Clause) and cotracker3 (cotracker3.CoTracker3Tracker,
CC BY-NC 4.0 like the published CoTracker3 model). torch is imported only by cotracker3.
"""
