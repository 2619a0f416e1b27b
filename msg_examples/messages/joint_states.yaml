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
- -1.1100392080822716e-16
- 0.4742103652340824
- -1.0246257173993464e-16
- 0.4088412578944232
- -8.38059532766397e-17
- 0.31529382437471065
- -6.354215553597249e-17
- 0.2308460824649561
- -4.7856259831933854e-17
- 0.17552646014337128
- -3.958915931431311e-17
velocity: []
effort: []
