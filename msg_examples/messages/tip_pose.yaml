# geometry_msgs/msg/PoseStamped on 'tip_pose' (Table 3, experiment 1, ground-mounted).
# ros2 topic pub --once /tip_pose geometry_msgs/msg/PoseStamped "$(cat msg_examples/messages/tip_pose.yaml)"
header:
  stamp:
    sec: 1700000000
    nanosec: 0
  frame_id: base_link
pose:
  position:
    x: -3.497435957657541e-17
    y: -0.10622594757575692
    z: 0.08678687502459308
  orientation:
    x: 0.7189976210665153
    y: -2.3390369792159087e-16
    z: 2.8275780562102193e-17
    w: 0.6950125329090775
