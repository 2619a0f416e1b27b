"""Bring up one robot: the estimator node and, where installed, robot_state_publisher with its URDF.

    ros2 launch snake_statics_ros snake_statics.launch.py [namespace:=left] [params_file:=ROBOT.yaml]
                                                          [use_sim_time:=true] [rviz:=true]

The URDF is made from ``params_file`` at launch (``snake-statics urdf``), so
the model and the TF tree cannot disagree. Under a namespace every topic is
the namespace's (``/left/cable_tensions``, ``/left/joint_states``) and
robot_state_publisher prefixes the TF frames (``left/base_link``); the node's
outputs stay in ``base_frame`` (set it to ``left/base_link`` in the parameter
file to match). Two robots: launch it twice with two namespaces.
"""

from __future__ import annotations

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, LogInfo, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from snake_statics_ros.launch_support import PACKAGE, default_params_file, frame_prefix, robot_description


def _installed(package: str) -> bool:
    try:
        get_package_share_directory(package)
    except PackageNotFoundError:
        return False
    return True


def _bring_up(context, *args, **kwargs):
    namespace = LaunchConfiguration("namespace").perform(context)
    params_file = LaunchConfiguration("params_file").perform(context)
    sim_time = LaunchConfiguration("use_sim_time").perform(context).lower() in ("true", "1")
    actions = [Node(package=PACKAGE, executable="snake_statics_node", name="snake_statics", namespace=namespace,
                    parameters=[params_file, {"use_sim_time": sim_time}], output="screen")]
    if _installed("robot_state_publisher"):
        actions.append(Node(package="robot_state_publisher", executable="robot_state_publisher",
                            namespace=namespace, output="screen",
                            parameters=[{"robot_description": robot_description(params_file),
                                         "frame_prefix": frame_prefix(namespace), "use_sim_time": sim_time}]))
    else:
        actions.append(LogInfo(msg="robot_state_publisher is not installed: no TF from joint_states"))
    if LaunchConfiguration("rviz").perform(context).lower() in ("true", "1"):
        if _installed("rviz2"):
            rviz = f"{get_package_share_directory(PACKAGE)}/rviz/snake_statics.rviz"
            actions.append(Node(package="rviz2", executable="rviz2", namespace=namespace, arguments=["-d", rviz],
                                parameters=[{"use_sim_time": sim_time}]))
        else:
            actions.append(LogInfo(msg="rviz2 is not installed"))
    return actions


def generate_launch_description() -> LaunchDescription:
    share = get_package_share_directory(PACKAGE)
    return LaunchDescription([
        DeclareLaunchArgument("namespace", default_value="", description="the robot's namespace (e.g. left)"),
        DeclareLaunchArgument("params_file", default_value=str(default_params_file(share)),
                              description="the robot's parameter file (the node's and the URDF's)"),
        DeclareLaunchArgument("use_sim_time", default_value="false", description="follow /clock"),
        DeclareLaunchArgument("rviz", default_value="false", description="start RViz with snake_statics.rviz"),
        OpaqueFunction(function=_bring_up),
    ])
