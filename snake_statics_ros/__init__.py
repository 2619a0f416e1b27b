"""snake_statics_ros: the thin rclpy node over snake_statics_core.

``node`` holds the estimator node; the message <-> array conversions it uses
are pure functions in :mod:`snake_statics_core.io.conversions` and
:mod:`snake_statics_core.io.messages` (shared with the offline replay).
"""

__all__: list[str] = []
