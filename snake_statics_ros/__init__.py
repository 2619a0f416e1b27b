"""snake_statics_ros: what needs rclpy, over snake_statics_core.

``node`` holds the estimator node (started by ``node_main``, which limits BLAS
to one thread first); it drives the core's
:class:`~snake_statics_core.app.estimator.Estimator`, the same the offline replay
runs. ``player`` plays recordings into the ROS graph, ``demo`` runs the node
on the bundled example, and ``cli`` is the ``snake-statics`` command (the
core's commands plus ``play`` and ``demo``).
"""

__all__: list[str] = []
