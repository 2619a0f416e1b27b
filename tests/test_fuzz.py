"""Readers and conversions under arbitrary input: a result or the project's own error, never another exception."""

from __future__ import annotations

import os
import shutil
from types import SimpleNamespace as NS

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from snake_statics_core.errors import DataFormatError, RejectedInput, SnakeStaticsError
from snake_statics_core.io import load_robot_params, read_measured_csv
from snake_statics_core.io import messages as M
from snake_statics_core.app.measured import measured_samples
from snake_statics_core.io.bag import jazzy_typestore, write_messages
from snake_statics_core.model import paper_data
from snake_statics_core.io.conversions import (measured_joints_from_message, measured_tip_from_message,
                                               orientation_from_message, TensionInput)

#: SNAKE_STATICS_FUZZ_EXAMPLES=2000 fuzzes harder than CI does.
FUZZ = settings(max_examples=int(os.environ.get("SNAKE_STATICS_FUZZ_EXAMPLES", "150")), deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                         HealthCheck.function_scoped_fixture])
cells = st.one_of(st.sampled_from(["", "nan", "inf", "-1", "1e309", "0x10", "1,2", '"', "\ufeff", "tension_1"]),
                  st.floats(allow_nan=True).map(repr), st.text(max_size=6))
columns = st.sampled_from(["stamp", "tension_1", "tension_2", "tension_3", "tension_4", "qx", "qy", "qz", "qw",
                           "tip_x", "tip_y", "tip_z", "theta_1", "theta_11", "theta_12", "tip_force_x", "bogus"])


@FUZZ
@given(st.lists(columns, min_size=0, max_size=10), st.lists(st.lists(cells, max_size=10), max_size=5),
       st.sampled_from(["\n", "\r\n"]))
def test_measured_csv_reader(tmp_path_factory, header, rows, newline):
    path = tmp_path_factory.mktemp("csv") / "data.csv"
    path.write_text(newline.join([",".join(header)] + [",".join(r) for r in rows]), encoding="utf-8")
    try:
        data = read_measured_csv(path, n_cables=4, n_joints=11, require_measurement=False)
    except DataFormatError as err:
        assert str(path) in str(err)
        return
    assert np.all(np.isfinite(data.tensions)) and np.all(data.tensions >= 0)


@FUZZ
@given(st.binary(max_size=200))
def test_measured_csv_reader_bytes(tmp_path_factory, blob):
    path = tmp_path_factory.mktemp("csvb") / "data.csv"
    path.write_bytes(b"tension_1,tension_2,tension_3,tension_4\n" + blob)
    try:
        read_measured_csv(path, n_cables=4, n_joints=11, require_measurement=False)
    except DataFormatError:
        pass


yaml_values = st.one_of(st.integers(-10**6, 10**6), st.floats(allow_nan=True, allow_infinity=True),
                        st.sampled_from(["12e-3", ".5", "~", "yes", "[1, 2]", "{a: 1}", "!!python/name:os.system",
                                         "*anchor", "&a [1]", "'x'", "1e400", "[.inf, 0, 0]"]))
keys = st.sampled_from(["n_links", "link_length", "contact_radius", "cable_radius", "orientation_angle",
                        "link_mass", "tip_force", "tip_moment", "cable_angles", "gravity", "tolerance", "bogus"])


def _read_or_refuse(path, text: str) -> None:
    """A parameter file of ``text``: read, or refused with the project's own error."""
    path.write_text(text, encoding="utf-8")
    try:
        load_robot_params(path)
    except DataFormatError:
        pass


@FUZZ
@given(st.dictionaries(keys, yaml_values, max_size=8), st.booleans())
def test_parameter_file_reader(tmp_path_factory, body, wrap):
    lines = "\n".join(f"    {k}: {v}" for k, v in body.items())
    text = f"snake_statics:\n  ros__parameters:\n{lines}\n" if wrap else lines
    _read_or_refuse(tmp_path_factory.mktemp("yaml") / "robot.yaml", text)


@FUZZ
@given(st.text(max_size=300))
def test_parameter_file_reader_text(tmp_path_factory, text):
    _read_or_refuse(tmp_path_factory.mktemp("yamlt") / "robot.yaml", text)


def _recording_bytes(tmp_path_factory):
    ts = jazzy_typestore()
    types = M.rosbags_types(ts)
    root = tmp_path_factory.mktemp("bag")
    items = [("cable_tensions", 10**9 + i, M.tensions(types, 10**9 + i, np.array([1.0, 1.0, 1.0, 2.0])))
             for i in range(20)]
    items.append(("base_orientation", 10**9, M.orientation(types, 10**9, np.array([0.0, 0.0, 0.0, 1.0]))))
    write_messages(root / "rec", items)
    return next((root / "rec").glob("*.mcap")).read_bytes()


@FUZZ
@given(st.data())
def test_recording_reader_with_damaged_bytes(tmp_path_factory, data):
    blob = bytearray(_BLOB.setdefault("mcap", _recording_bytes(tmp_path_factory)))
    cut = data.draw(st.integers(0, len(blob)))
    flips = data.draw(st.lists(st.tuples(st.integers(0, len(blob) - 1), st.integers(0, 255)), max_size=8))
    for i, v in flips:
        blob[i] = v
    path = tmp_path_factory.mktemp("dam") / "rec.mcap"
    path.write_bytes(bytes(blob[:cut]) if data.draw(st.booleans()) else bytes(blob))
    try:
        measured_samples(path, paper_data.experiment_robot())      # every message read and converted
    except DataFormatError:
        pass
    shutil.rmtree(path.parent, ignore_errors=True)


_BLOB: dict[str, bytes] = {}
numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 5))
stamps = st.tuples(st.integers(-2**31, 2**31 - 1), st.integers(0, 10**9 - 1))


@FUZZ
@given(stamps, st.lists(st.sampled_from(["cable_1", "cable_2", "cable_3", "cable_4", "rope", ""]), max_size=5),
       st.lists(numbers, max_size=5), st.lists(numbers, max_size=2), st.lists(numbers, max_size=2))
def test_tension_conversion(stamp, names, effort, position, velocity):
    msg = NS(header=NS(stamp=NS(sec=stamp[0], nanosec=stamp[1])), name=names, effort=effort, position=position,
             velocity=velocity)
    t = np.full(4, np.nan)
    try:
        s = TensionInput(("cable_1", "cable_2", "cable_3", "cable_4")).read(msg, t)
    except RejectedInput:
        return
    assert s > 0 and np.all(np.isfinite(t)) and np.all(t >= 0) and np.all(t <= 1e5)


@FUZZ
@given(stamps, st.lists(numbers, min_size=4, max_size=4), st.lists(numbers, max_size=10))
def test_orientation_conversion(stamp, q, cov):
    msg = NS(header=NS(stamp=NS(sec=stamp[0], nanosec=stamp[1])), orientation=NS(x=q[0], y=q[1], z=q[2], w=q[3]),
             orientation_covariance=cov)
    try:
        s, quat, c = orientation_from_message(msg)
    except RejectedInput:
        return
    assert abs(np.linalg.norm(quat) - 1.0) < 1e-9
    assert c is None or np.linalg.eigvalsh(c)[0] >= -1e-9 * np.max(np.abs(c))


@FUZZ
@given(stamps, st.lists(numbers, min_size=3, max_size=3),
       st.lists(st.sampled_from(["joint_1", "joint_11", "joint_12", "x"]), max_size=4), st.lists(numbers, max_size=4),
       st.sampled_from(["base_link", "", "world"]))
def test_measurement_conversions(stamp, position, names, values, frame):
    header = NS(stamp=NS(sec=stamp[0], nanosec=stamp[1]), frame_id=frame)
    for convert in (lambda: measured_tip_from_message(NS(header=header, pose=NS(position=NS(
                        x=position[0], y=position[1], z=position[2])))),
                    lambda: measured_joints_from_message(NS(header=header, name=names, position=values), 11)):
        try:
            convert()
        except SnakeStaticsError as err:
            assert isinstance(err, RejectedInput)


def test_recording_with_a_damaged_schema_is_refused(tmp_path_factory, tmp_path):
    """A byte flipped in the embedded Imu schema renames a field: refused, never an AttributeError.

    Found by the fuzz test above: rosbags builds its types from the recording's
    own schema, so a damaged one yields messages without the fields we read.
    """
    blob = _BLOB.setdefault("mcap", _recording_bytes(tmp_path_factory))
    field = b"float64[9] orientation_covariance"
    assert field in blob
    path = tmp_path / "rec.mcap"
    path.write_bytes(blob.replace(field, b"float64[9] orientation_covariancX"))
    with pytest.raises(DataFormatError, match="base_orientation: the recording's definition of sensor_msgs/msg/Imu"):
        measured_samples(path, paper_data.experiment_robot())
