# geometry_msgs/msg/PoseStamped on 'measured_tip_pose' (Table 3, experiment 1, ground-mounted).
# ros2 topic pub --once /measured_tip_pose geometry_msgs/msg/PoseStamped "$(cat msg_examples/messages/measured_tip_pose.yaml)"
header:
  stamp:
    sec: 1700000000
    nanosec: 0
  frame_id: base_link
pose:
  position:
    x: 0.0
    y: -0.10719
    z: 0.08544
  orientation:
    x: 0.0
    y: 0.0
    z: 0.0
    w: 1.0
