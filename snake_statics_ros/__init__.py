"""snake_statics_ros: the thin rclpy node over snake_statics_core.

``conversions`` turns messages into arrays and results into messages (pure
functions, testable without ROS); ``node`` holds the estimator node.
"""

__all__: list[str] = []
