"""The node's inverse outputs as CDR bytes (``io/cdr.py``, CommandEncoder): what rclpy reads back from them is the
message the builders make, for any stamp, tensions, tip and frame; and the bytes are rosbags' own."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from snake_statics_core.io import messages
from snake_statics_core.io.bag import jazzy_typestore
from snake_statics_core.io.cdr import CommandEncoder

TYPESTORE = jazzy_typestore()
finite = st.floats(-1e3, 1e3, allow_nan=False)


@pytest.mark.parametrize("frame,names", [("base_link", ("cable_1", "cable_2", "cable_3", "cable_4")),
                                         ("robot_a/base", tuple(f"c{k}" for k in range(8))), ("", ("x",))])
@settings(max_examples=30, deadline=None)
@given(stamp=st.integers(1, 2**31 * 10**9 - 1), data=st.data())
def test_the_bytes_read_back_as_the_builders_messages(frame, names, stamp, data):
    enc = CommandEncoder(TYPESTORE, frame, names)
    tensions = data.draw(st.lists(finite, min_size=len(names), max_size=len(names)))
    pose = data.draw(st.lists(finite, min_size=7, max_size=7))
    command, tip = enc.encode(stamp, np.array(tensions), pose[:3], pose[3:])
    js = deserialize_message(command, JointState)
    assert (js.header.stamp.sec, js.header.stamp.nanosec) == divmod(stamp, 10**9)
    assert js.header.frame_id == frame and list(js.name) == list(names)
    assert list(js.effort) == tensions and len(js.position) == 0 and len(js.velocity) == 0
    ps = deserialize_message(tip, PoseStamped)
    assert (ps.header.stamp.sec, ps.header.stamp.nanosec, ps.header.frame_id) == divmod(stamp, 10**9) + (frame,)
    p, q = ps.pose.position, ps.pose.orientation
    assert [p.x, p.y, p.z, q.x, q.y, q.z, q.w] == pose
    types = messages.rosbags_types(TYPESTORE)
    assert command == bytes(TYPESTORE.serialize_cdr(messages.tension_command(types, stamp, frame, names, tensions),
                                                    "sensor_msgs/msg/JointState"))
    assert tip == bytes(TYPESTORE.serialize_cdr(messages.pose_stamped(types, stamp, frame, pose[:3], pose[3:]),
                                                "geometry_msgs/msg/PoseStamped"))


def test_a_stamp_outside_int32_seconds_is_refused_not_wrapped():
    enc = CommandEncoder(TYPESTORE, "base_link", ("a", "b"))
    with pytest.raises(struct.error):
        enc.encode(2**31 * 10**9, [1.0, 2.0], [0, 0, 0], [0, 0, 0, 1])
