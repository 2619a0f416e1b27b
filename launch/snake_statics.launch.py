"""Bring up one robot: the estimator node and, where installed, robot_state_publisher with its URDF.

    ros2 launch snake_statics_ros snake_statics.launch.py [namespace:=left] [params_file:=ROBOT.yaml]
        [extra_params_file:=MORE.yaml] [frame_prefix:=auto] [remappings:="FROM:=TO ..."]
        [managed:=true [autostart:=true]] [use_sim_time:=true] [rviz:=true]

The URDF is made from ``params_file`` at launch (``snake-statics urdf``), so
the model and the TF tree cannot disagree. Under a namespace every topic is
the namespace's (``/left/cable_tensions``, ``/left/joint_states``), and the
node and robot_state_publisher share one ``frame_prefix`` (``auto``: the
namespace's, ``left/``): TF has ``left/base_link`` .. ``left/tip`` and every
output of the node is in ``left/base_link``; RViz gets a copy of
``snake_statics.rviz`` whose fixed frame and RobotModel follow the prefix.
Two robots: launch it twice with two namespaces.

``extra_params_file`` is read after ``params_file`` (its keys win: run-time
settings, a driver's ``cable_names``). ``remappings`` remaps the node's topics;
robot_state_publisher follows the node's ``joint_states`` wherever it goes. A
ros2_control driver (its joint_state_broadcaster publishes the motors' efforts
on ``joint_states``): ``remappings:="cable_tensions:=joint_states
joint_states:=estimated_joint_states"`` with the motors' joint names as
``cable_names`` (README, "A ros2_control driver"). ``managed:=true`` starts
``snake_statics_managed_node`` (unconfigured, for a lifecycle manager);
``autostart:=true`` configures and activates it at launch.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, LogInfo, OpaqueFunction, RegisterEventHandler
from launch.events import matches_action
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode, Node
from launch_ros.event_handlers import OnStateTransition
from launch_ros.events.lifecycle import ChangeState
from lifecycle_msgs.msg import Transition

from snake_statics_ros.launch_support import (PACKAGE, default_params_file, launch_frame_prefix, parse_remappings,
                                              robot_description, rviz_config, state_publisher_remappings)


def _installed(package: str) -> bool:
    try:
        get_package_share_directory(package)
    except PackageNotFoundError:
        return False
    return True


def _flag(context, name: str) -> bool:
    return LaunchConfiguration(name).perform(context).lower() in ("true", "1")


def _transition(node, transition_id: int) -> EmitEvent:
    return EmitEvent(event=ChangeState(lifecycle_node_matcher=matches_action(node), transition_id=transition_id))


def _bring_up(context, *args, **kwargs):
    namespace = LaunchConfiguration("namespace").perform(context)
    params_file = LaunchConfiguration("params_file").perform(context)
    extra = LaunchConfiguration("extra_params_file").perform(context)
    prefix = launch_frame_prefix(LaunchConfiguration("frame_prefix").perform(context), namespace)
    remaps = parse_remappings(LaunchConfiguration("remappings").perform(context))
    sim_time = _flag(context, "use_sim_time")
    parameters = [params_file, *([extra] if extra else []), {"frame_prefix": prefix, "use_sim_time": sim_time}]
    managed = _flag(context, "managed")
    kind = LifecycleNode if managed else Node
    node = kind(package=PACKAGE, executable="snake_statics_managed_node" if managed else "snake_statics_node",
                name="snake_statics", namespace=namespace, parameters=parameters, remappings=remaps, output="screen")
    actions = [node]
    if managed and _flag(context, "autostart"):        # configure, then activate once inactive
        actions = [RegisterEventHandler(OnStateTransition(
                       target_lifecycle_node=node, goal_state="inactive",
                       entities=[_transition(node, Transition.TRANSITION_ACTIVATE)])),
                   node, _transition(node, Transition.TRANSITION_CONFIGURE)]
    if _installed("robot_state_publisher"):
        actions.append(Node(package="robot_state_publisher", executable="robot_state_publisher",
                            namespace=namespace, output="screen", remappings=state_publisher_remappings(remaps),
                            parameters=[{"robot_description": robot_description(params_file),
                                         "frame_prefix": prefix, "use_sim_time": sim_time}]))
    else:
        actions.append(LogInfo(msg="robot_state_publisher is not installed: no TF from joint_states"))
    if _flag(context, "rviz"):
        if _installed("rviz2"):
            shipped = Path(get_package_share_directory(PACKAGE)) / "rviz" / "snake_statics.rviz"
            fd, rviz = tempfile.mkstemp(prefix=f"snake_statics_{prefix.strip('/') or 'root'}_", suffix=".rviz")
            with os.fdopen(fd, "w", encoding="utf-8") as fh:   # the fixed frame and RobotModel follow the prefix
                fh.write(rviz_config(shipped.read_text(encoding="utf-8"), prefix))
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
        DeclareLaunchArgument("extra_params_file", default_value="",
                              description="a second parameter file for the node, read after params_file"),
        DeclareLaunchArgument("frame_prefix", default_value="auto",
                              description="prefix of every TF frame and output frame (auto: the namespace's, "
                                          "left/; empty or ending in /)"),
        DeclareLaunchArgument("remappings", default_value="",
                              description="the node's topic remaps, FROM:=TO separated by spaces; "
                                          "robot_state_publisher follows joint_states"),
        DeclareLaunchArgument("managed", default_value="false",
                              description="start the managed (lifecycle) node, unconfigured"),
        DeclareLaunchArgument("autostart", default_value="false",
                              description="with managed: configure and activate it at launch"),
        DeclareLaunchArgument("use_sim_time", default_value="false", description="follow /clock"),
        DeclareLaunchArgument("rviz", default_value="false", description="start RViz with snake_statics.rviz"),
        OpaqueFunction(function=_bring_up),
    ])
