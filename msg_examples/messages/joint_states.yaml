# sensor_msgs/msg/JointState on 'joint_states' (Table 3, experiment 1, ground-mounted).
# ros2 topic pub --once /joint_states sensor_msgs/msg/JointState "$(cat msg_examples/messages/joint_states.yaml)"
header:
  stamp:
    sec: 1700000000
    nanosec: 0
  frame_id: base_link
name:
- joint_1
- joint_2
- joint_3
- joint_4
- joint_5
- joint_6
- joint_7
- joint_8
- joint_9
- joint_10
- joint_11
position:
- -1.8076536919785928e-16
- 0.47421036523408217
- -1.4178062815505742e-16
- 0.40884125789442305
- -1.2296204752443354e-16
- 0.31529382437471054
- -8.859295572428755e-17
- 0.23084608246495603
- -7.898605067210619e-17
- 0.17552646014337134
- -3.9913614423643204e-17
velocity: []
effort: []
