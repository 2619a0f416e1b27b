# sensor_msgs/msg/Imu on 'base_orientation' (Table 3, experiment 1, ground-mounted).
# ros2 topic pub --once /base_orientation sensor_msgs/msg/Imu "$(cat msg_examples/messages/base_orientation.yaml)"
header:
  stamp:
    sec: 1700000000
    nanosec: 0
  frame_id: base_link
orientation:
  x: 0.0
  y: 0.0
  z: 0.0
  w: 1.0
orientation_covariance:
- 0.0
- 0.0
- 0.0
- 0.0
- 0.0
- 0.0
- 0.0
- 0.0
- 0.0
angular_velocity:
  x: 0.0
  y: 0.0
  z: 0.0
angular_velocity_covariance:
- -1.0
- 0.0
- 0.0
- 0.0
- 0.0
- 0.0
- 0.0
- 0.0
- 0.0
linear_acceleration:
  x: 0.0
  y: 0.0
  z: 0.0
linear_acceleration_covariance:
- -1.0
- 0.0
- 0.0
- 0.0
- 0.0
- 0.0
- 0.0
- 0.0
- 0.0
