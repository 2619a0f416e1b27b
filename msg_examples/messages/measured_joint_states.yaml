# sensor_msgs/msg/JointState on 'measured_joint_states' (Table 3, experiment 1, ground-mounted).
# ros2 topic pub --once /measured_joint_states sensor_msgs/msg/JointState "$(cat msg_examples/messages/measured_joint_states.yaml)"
header:
  stamp:
    sec: 1700000000
    nanosec: 0
  frame_id: ''
name:
- joint_2
- joint_4
- joint_6
- joint_8
- joint_10
position:
- 0.4623377188532979
- 0.40020399748229973
- 0.3227113786937515
- 0.2405063709248186
- 0.17784905077822216
velocity: []
effort: []
