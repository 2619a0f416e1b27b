# sensor_msgs/msg/JointState on 'cable_tensions' (Table 3, experiment 1, ground-mounted).
# ros2 topic pub --once /cable_tensions sensor_msgs/msg/JointState "$(cat msg_examples/messages/cable_tensions.yaml)"
header:
  stamp:
    sec: 1700000000
    nanosec: 0
  frame_id: ''
name:
- cable_1
- cable_2
- cable_3
- cable_4
position: []
velocity: []
effort:
- 0.98
- 0.98
- 0.98
- 1.96
