# geometry_msgs/msg/PoseStamped on 'tip_pose' (Table 3, experiment 1, ground-mounted).
# ros2 topic pub --once /tip_pose geometry_msgs/msg/PoseStamped "$(cat msg_examples/messages/tip_pose.yaml)"
header:
  stamp:
    sec: 1700000000
    nanosec: 0
  frame_id: base_link
pose:
  position:
    x: -2.1641390241165254e-17
    y: -0.10622594757575694
    z: 0.08678687502459302
  orientation:
    x: 0.7189976210665155
    y: -1.4726204252755247e-16
    z: 1.2516798715457573e-17
    w: 0.6950125329090774
