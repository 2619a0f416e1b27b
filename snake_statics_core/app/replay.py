"""Offline replay: a recording through the estimator, an application beside the node.

A transport like the node: messages are taken in recording order and handed
to the same :class:`~snake_statics_core.app.estimator.Estimator` the node
runs (validation, time policy, orientation pairing, solving, compliance,
force estimates, rejections and their counts), so live and offline agree
message for message; the outputs are encoded as the node encodes them and
written beside the inputs. Tension samples go to the estimator a chunk at a
time; a measurement first has the samples before it solved (it pairs, as
live, with the samples solved before it), and the force estimates of the
measurements of a stretch are made in one batch.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator

import numpy as np
import numpy.typing as npt

from ..errors import DataFormatError, NoEquilibriumError, Rejection, RejectedInput
from ..io import messages
from ..io.bag import TopicNames, jazzy_typestore, recording_messages, write_recording
from ..io.cdr import CDR_TYPES, COVARIANCE_TYPE, OutputEncoder, encode_matrices
from ..io.writers import StampedEstimatesWriter
from ..io.messages import MATRIX_LABELS
from ..model.params import RobotParams
from ..solvers import batch_rows
from .estimates import Estimates
from .estimator import Estimator, EstimatorSettings, PairedMeasurement, Prepared, TensionOutcome, WrenchOutcome

__all__ = ["recorded_tensions", "ReplayResult", "replay", "replay_files", "check_estimated", "OUTPUT_TOPICS"]

FloatArray = npt.NDArray[np.float64]

#: The topics a replay writes (keys of TopicNames), with their types, in the order of their indices.
OUTPUT_TOPICS = {**CDR_TYPES, "tip_pose_with_covariance": COVARIANCE_TYPE, "tip_compliance": "std_msgs/msg/Float64MultiArray",
                 "estimated_tip_wrench": "geometry_msgs/msg/WrenchStamped",
                 "tip_wrench_covariance": "std_msgs/msg/Float64MultiArray"}
_WRENCH, _WRENCH_COV = list(OUTPUT_TOPICS).index("estimated_tip_wrench"), list(OUTPUT_TOPICS).index(
    "tip_wrench_covariance")


@dataclass(frozen=True)
class ReplayResult:
    """Outcome of an offline replay: one row per tension message that passed validation and pairing.

    Attributes
    ----------
    stamps : (n,) int [ns]; theta : (n, n_joints) [rad]; tips : (n, 3) [m];
    converged : (n,) bool; orientations : (n, 4) q_wb used for each row;
    rejected : {Rejection value: count}, every message not used (no equilibrium included);
    n_written : messages in the output recording;
    unstable : (n,) bool, converged to an unstable equilibrium;
    counts : {key: count} of the estimator (tensions, orientations, measurements, time_jumps, wrenches);
    replaced : output topics the input recording already held, not copied (the replay's replace them).
    """

    stamps: npt.NDArray[np.int64]
    theta: FloatArray
    tips: FloatArray
    converged: npt.NDArray[np.bool_]
    orientations: FloatArray
    rejected: dict[str, int]
    n_written: int = 0
    unstable: npt.NDArray[np.bool_] | None = None
    counts: dict[str, int] | None = None
    replaced: tuple[str, ...] = ()


class _Rows:
    """The rows of a ReplayResult, gathered chunk by chunk (``keep`` False: none, memory stays flat however
    long the recording), each chunk also handed to ``on_rows``."""

    def __init__(self, keep: bool = True, on_rows: Callable[[Estimates, FloatArray], None] | None = None) -> None:
        self.parts: list[tuple[np.ndarray, ...]] = []
        self.keep, self.on_rows = keep, on_rows

    def add(self, batch: Estimates, orientations: FloatArray) -> None:
        if self.on_rows is not None:
            self.on_rows(batch, orientations)
        if self.keep:
            self.parts.append((batch.stamps, batch.theta, batch.tip_position, batch.converged, orientations,
                               batch.unstable))

    def result(self, params: RobotParams, est: Estimator, n_written: int, replaced: tuple[str, ...]) -> ReplayResult:
        shapes = ((), (params.n_joints,), (3,), (), (4,), ())
        dtypes = (np.int64, float, float, bool, float, bool)
        cols = [np.concatenate([part[i] for part in self.parts]) if self.parts else np.zeros((0,) + shape, dtype)
                for i, (shape, dtype) in enumerate(zip(shapes, dtypes))]
        stamps, theta, tips, converged, orientations, unstable = cols
        return ReplayResult(stamps, theta, tips, converged, orientations, dict(est.rejections.totals), n_written,
                            unstable, dict(est.counts.totals), replaced)


class _Outputs:
    """The replay's output messages as (recording time [ns], topic index, CDR bytes), in time order."""

    def __init__(self, est: Estimator, base_frame: str) -> None:
        self.est, self.base_frame = est, base_frame
        self.ts = jazzy_typestore()
        self.types = messages.rosbags_types(self.ts)
        self.encoder: OutputEncoder | None = None

    def tensions(self, batch: Estimates, times: list[int]) -> list[tuple[int, int, bytes]]:
        """joint_states, tip_pose, backbone, tip_pose_with_covariance and tip_compliance (topic indices 0-4) of
        every solved row."""
        ok = np.flatnonzero(batch.converged)
        if not ok.size:
            return []
        if self.encoder is None:
            self.encoder = OutputEncoder(self.ts, batch.row(int(ok[0])), self.base_frame)
        assert batch.tip_covariance is not None and batch.compliance is not None
        data = self.encoder.encode(batch.stamps[ok], batch.theta[ok], batch.backbone[ok], batch.path_orientations[ok],
                                   batch.tip_covariance[ok])
        streams = [data[key] for key in (*CDR_TYPES, "tip_pose_with_covariance")] + [
            encode_matrices(self.ts, batch.compliance[ok], MATRIX_LABELS["tip_compliance"])]
        return [(times[r], k, stream[j]) for j, r in enumerate(ok) for k, stream in enumerate(streams)]

    def wrenches(self, outcomes: list[WrenchOutcome], times: list[int]) -> list[tuple[int, int, bytes]]:
        """estimated_tip_wrench and tip_wrench_covariance of every estimated measurement."""
        done = [(t, o) for t, o in zip(times, outcomes) if o.force is not None]
        if not done:
            return []
        cov = encode_matrices(self.ts, np.array([o.covariance for _, o in done]), MATRIX_LABELS["tip_wrench_covariance"])
        out = []
        for (t, o), c in zip(done, cov):
            msg = messages.tip_wrench(self.types, o.stamp, self.base_frame, o.force)
            out.append((t, _WRENCH, bytes(self.ts.serialize_cdr(msg, OUTPUT_TOPICS["estimated_tip_wrench"]))))
            out.append((t, _WRENCH_COV, c))
        return out


def recorded_tensions(est: Estimator, data: bytes, now: float, path: str | Path) -> Prepared | TensionOutcome:
    """A recorded cable_tensions message (its CDR bytes) prepared by the estimator, as the live node's; bytes
    that do not read as a JointState at all are a damaged recording, not a rejection (DataFormatError)."""
    p = est.prepare(data, now)
    if isinstance(p, TensionOutcome) and p.rejection is Rejection.TENSIONS_CDR:
        raise DataFormatError(f"{path}: truncated or corrupt recording: a cable_tensions message is no JointState "
                              f"({p.message})")
    return p


def _stream(est: Estimator, in_path: str | Path, topics: TopicNames, rows: _Rows, outputs: _Outputs | None,
            chunk: int) -> Iterator[tuple[int, int, bytes]]:
    """Take the recording's messages in order through the estimator; yield the outputs in time order (None:
    nothing is written, so neither the output messages nor the covariances and compliances are made)."""
    tensions: list[Prepared] = []
    tension_times: list[int] = []
    measurements: list[PairedMeasurement] = []
    measurement_times: list[int] = []
    held: list[tuple[int, int, bytes]] = []

    def solve_tensions() -> None:
        if tensions:
            writing = outputs is not None
            batch = est.estimate(tensions, [t * 1e-9 for t in tension_times], covariance=writing, compliance=writing)
            rows.add(batch, np.array([p.orientation for p in tensions]))
            if outputs is not None:
                held.extend(outputs.tensions(batch, tension_times))
            tensions.clear()
            tension_times.clear()

    def release() -> list[tuple[int, int, bytes]]:
        solve_tensions()
        forces = est.estimate_forces(measurements, [t * 1e-9 for t in measurement_times])
        wrenches = [] if outputs is None else outputs.wrenches(forces, measurement_times)
        measurements.clear()
        measurement_times.clear()
        out = list(heapq.merge(held, wrenches, key=lambda item: (item[0], item[1])))
        held.clear()
        return out

    for key, log_time, msg in recording_messages(in_path, topics):
        now = log_time * 1e-9
        if key == "base_orientation":
            est.orientation_message(msg, now)
        elif key == "cable_tensions":
            p = recorded_tensions(est, msg, now, in_path)
            if isinstance(p, Prepared):
                tensions.append(p)
                tension_times.append(log_time)
                if len(tensions) >= chunk:
                    solve_tensions()
        else:
            try:
                stamp, tip, theta_m = est.convert_measurement(msg, "tip" if key == "measured_tip_pose" else "joints",
                                                              now)
            except RejectedInput:
                continue                                       # counted by the estimator
            solve_tensions()                                   # it pairs with the samples solved before it
            paired = est.pair_measurement(stamp, tip, theta_m, now)
            if isinstance(paired, PairedMeasurement):
                measurements.append(paired)
                measurement_times.append(log_time)
        if len(held) >= 4 * chunk or len(measurements) >= chunk:
            yield from release()
    yield from release()


def replay(in_path: str | Path, params: RobotParams, out_path: str | Path | None, *,
           topics: TopicNames = TopicNames(), storage: str = "mcap",
           settings: EstimatorSettings = EstimatorSettings(), base_frame: str = "base_link",
           progress: Callable[[int, int], None] | None = None, chunk: int | None = None, keep_rows: bool = True,
           on_rows: Callable[[Estimates, FloatArray], None] | None = None) -> ReplayResult:
    """Estimate every tension and measurement message of a recording; write the outputs next to the inputs.

    The new recording (``out_path``; None = do not write, and then no output message, covariance or
    compliance is made) holds every input message unchanged (except earlier outputs on the output topics,
    which are replaced and named in ``ReplayResult.replaced``) plus, for each solved
    tension message, ``joint_states``, ``tip_pose``, ``backbone``,
    ``tip_pose_with_covariance`` (the noise of ``settings.tension_stddev`` and of
    the orientations) and ``tip_compliance`` stamped with its header stamp and recorded at its
    recording time, and for every measured_tip_pose or measured_joint_states
    message ``estimated_tip_wrench`` and ``tip_wrench_covariance`` recorded at
    the measurement's time, as the live node publishes them (the node
    rate-limits tip_compliance; offline every estimate has one). Samples are
    solved and their outputs encoded ``chunk`` at a time while the recording
    is written (default: the solver's batch, :func:`~snake_statics_core.solvers.batch_rows`, so that a chunk's
    engine blocks, 5.6 kB a sample of 12 links, are made once and never joined). ``on_rows(estimates, orientations)`` receives every chunk of
    rows as it is solved (a CSV written as the replay goes); ``keep_rows``
    False leaves the result's per-row arrays empty (its counts stay), so
    memory does not grow with the recording.
    """
    est = Estimator(params, settings, frame=base_frame)
    chunk = batch_rows(params.n_joints) if chunk is None else chunk
    rows = _Rows(keep_rows, on_rows)
    outputs = _stream(est, in_path, topics, rows, None if out_path is None else _Outputs(est, base_frame), chunk)
    n_written, replaced = 0, ()
    if out_path is None:
        for _ in outputs:
            pass
    else:
        out_topics = [(topics.absolute(k), OUTPUT_TOPICS[k]) for k in OUTPUT_TOPICS]
        n_written, replaced = write_recording(in_path, out_path, out_topics, outputs, storage=storage,
                                              progress=progress, replace=[topics.absolute(k) for k in OUTPUT_TOPICS])
    return rows.result(params, est, n_written, tuple(replaced))


def replay_files(in_path: str | Path, params: RobotParams, out_path: str | Path, csv_path: str | Path | None = None,
                 *, topics: TopicNames = TopicNames(), storage: str = "mcap",
                 settings: EstimatorSettings = EstimatorSettings(), base_frame: str = "base_link",
                 progress: Callable[[int, int], None] | None = None) -> ReplayResult:
    """What ``snake-statics replay`` does with one recording: :func:`replay` into the recording ``out_path`` and,
    if given, the estimates as CSV (``csv_path``: ``replay --csv``'s columns, written as the replay goes); the
    result keeps counts, no per-row arrays. Both outputs are atomic; in an
    :func:`~snake_statics_core.io.outputs.output_group` they appear together at its end (the command line and
    a dataset's tasks run it in one), so that :func:`check_estimated` raising there keeps neither."""
    if csv_path is None:
        return replay(in_path, params, out_path, topics=topics, storage=storage, settings=settings,
                      base_frame=base_frame, progress=progress, keep_rows=False)
    with StampedEstimatesWriter(csv_path, params.n_joints) as csv:
        return replay(in_path, params, out_path, topics=topics, storage=storage, settings=settings,
                      base_frame=base_frame, progress=progress, keep_rows=False,
                      on_rows=lambda batch, orientations: csv.write(batch.stamps, batch.theta, batch.tip_position,
                                                                    batch.converged, batch.unstable))


def check_estimated(result: ReplayResult, in_path: str | Path) -> None:
    """NoEquilibriumError naming the recording if not one of its tension messages was estimated (a replay that
    estimates nothing fails: its outputs would hold no estimate)."""
    n_tensions = result.counts.get("tensions", 0) if result.counts else 0
    if not (result.counts or {}).get("estimated", 0):
        raise NoEquilibriumError(f"{in_path}: not one of its {n_tensions} tension messages could be estimated"
                                 + (f" ({sum(result.rejected.values())} rejected)" if result.rejected else ""))
