"""Measured data for a diagnosis, from a measured-data CSV or from a recording's measurement messages."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import numpy.typing as npt

from ..errors import InputError, RejectedInput
from ..io.bag import TopicNames, recording_messages
from ..io.measured import read_measured_csv
from ..model.measured import MeasuredSet
from ..model.params import RobotParams
from .estimator import Estimator, EstimatorSettings, Prepared
from .replay import recorded_tensions

__all__ = ["measured_set", "measured_samples", "is_recording"]

FloatArray = npt.NDArray[np.float64]


def is_recording(path: str | Path) -> bool:
    """Whether :func:`measured_set` reads ``path`` as a recording (anything but a ``*.csv``)."""
    return Path(path).suffix.lower() != ".csv"


def measured_set(path: str | Path, params: RobotParams, settings: EstimatorSettings = EstimatorSettings(), *,
                 frame: str = "base_link") -> MeasuredSet:
    """The measured samples of a file: a measured-data CSV (``*.csv``) or a recording (see
    :func:`measured_samples`; ``frame``: the frame its measured tips must be in), for a diagnosis.

    Raises
    ------
    InputError
        A CSV with a tip force per row (the diagnosis models a constant one), a recording without a
        measurement stamped like a tension message, or one with messages the diagnosis cannot use.
    """
    if not is_recording(path):
        data = read_measured_csv(path, n_cables=params.n_cables, n_joints=params.n_joints)
        if data.tip_forces is not None:
            raise InputError(f"{data.source}: diagnose does not model a tip force per row (columns tip_force_x..z); "
                             f"put a constant tip_force in the parameter file instead")
        return data
    tensions, q, tips, thetas, rejected = measured_samples(path, params, settings=settings, frame=frame)
    if not len(tensions):
        raise InputError(f"{path}: no measured_tip_pose or measured_joint_states stamped like a tension message")
    if rejected:
        raise InputError(f"{path}: messages the diagnosis cannot use: "
                         + ", ".join(f"{v} x {k}" for k, v in sorted(rejected.items())))
    return MeasuredSet(tensions, q, tips, thetas)


def measured_samples(path: str | Path, params: RobotParams, topics: TopicNames = TopicNames(),
                     settings: EstimatorSettings = EstimatorSettings(), frame: str = "base_link"
                     ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, dict[str, int]]:
    """The measured equilibria of a recording, for a diagnosis.

    Each tension message is paired with its orientation by the estimator; a
    measured tip or angle counts for the tension message with the same stamp.
    Returns tensions (n, n_cables), q_wb (n, 4), tips (n, 3) and angles
    (n, n_joints) (NaN = not measured), and the rejections by key. A measured tip must be in ``frame`` (the
    node's frame_prefix + base_frame).
    """
    est = Estimator(params, settings, frame=frame)
    prepared: dict[int, Prepared] = {}
    tips: dict[int, FloatArray] = {}
    thetas: dict[int, FloatArray] = {}
    for key, log_time, msg in recording_messages(path, topics):
        now = log_time * 1e-9
        try:
            if key == "base_orientation":
                est.orientation_message(msg, now)
            elif key == "cable_tensions":
                p = recorded_tensions(est, msg, now, path)
                if isinstance(p, Prepared):
                    prepared[p.stamp] = p
            else:
                stamp, tip, row = est.convert_measurement(msg, "tip" if key == "measured_tip_pose" else "joints",
                                                          now, as_measured=True)    # the diagnosis fits the frame
                if tip is not None:
                    tips[stamp] = tip
                else:
                    thetas[stamp] = np.where(np.isfinite(row), row, thetas.get(stamp, row))
        except RejectedInput:
            pass                                           # counted by the estimator
    rows = [s for s in prepared if s in tips or s in thetas]
    nan3, nanj = np.full(3, np.nan), np.full(params.n_joints, np.nan)
    return (np.array([prepared[s].tensions for s in rows]).reshape(len(rows), params.n_cables),
            np.array([prepared[s].orientation for s in rows]).reshape(len(rows), 4),
            np.array([tips.get(s, nan3) for s in rows]).reshape(len(rows), 3),
            np.array([thetas.get(s, nanj) for s in rows]).reshape(len(rows), params.n_joints),
            dict(est.rejections.totals))
