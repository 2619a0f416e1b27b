"""Offline replay: a recording through the estimator, an application beside the node.

Messages are taken in recording order by the same :class:`~snake_statics_core.app.estimator.Estimator`
the node uses (validation, time policy, orientation pairing, rejections and
their counts), so live and offline agree message for message. Only the
solving differs in form: offline, the prepared samples are solved in
batches (seeded warm starts, the estimator's policy of re-solving cold any
warm result that failed or ended unstable), and the measurements are paired
with the samples solved before them in the same timeline, as live.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator

import numpy as np
import numpy.typing as npt

from ..analysis.compliance import tip_compliance
from ..errors import Rejection, RejectedInput
from .estimator import FORCE_REJECTIONS, Estimator, EstimatorSettings, Prepared
from ..analysis.force_estimation import ForceStatus, MeasuredForce, classify_measurement, estimate_measured_forces
from ..model.geometry import matrix_to_quaternion
from ..io import messages
from ..io.bag import TopicNames, jazzy_typestore, recording_messages, write_recording
from ..io.cdr import CDR_TYPES, OutputEncoder, encode_matrices
from ..io.conversions import make_estimate
from ..io.messages import MATRIX_LABELS
from ..model.kinematics import chain_frames
from ..model.params import RobotParams
from ..solvers import BatchSolveResult, solve_batch
from ..model.loads import Load

__all__ = ["ReplayResult", "replay", "solve_recording", "OUTPUT_TOPICS"]

FloatArray = npt.NDArray[np.float64]

#: The topics a replay writes (keys of TopicNames), with their types.
OUTPUT_TOPICS = {**CDR_TYPES, "tip_compliance": "std_msgs/msg/Float64MultiArray",
                 "estimated_tip_wrench": "geometry_msgs/msg/WrenchStamped",
                 "tip_wrench_covariance": "std_msgs/msg/Float64MultiArray"}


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


def solve_recording(params: RobotParams, tensions: FloatArray, gravity: FloatArray, settings: EstimatorSettings,
                    stride: int = 8) -> BatchSolveResult:
    """Batched solves of a recording's samples in time order, with the estimator's warm-start policy.

    Every ``stride``-th sample is solved cold and the others start from the
    seed before them; a warm result that did not converge or is unstable is
    solved again cold and the cold result is kept, as the node does.
    """
    n = tensions.shape[0]
    options = dict(solver=settings.solver, **settings.solver_options())
    if settings.solver != "newton" or n < 4 * stride:
        return solve_batch(params, tensions, gravity, **options)
    seeds = np.arange(0, n, stride)
    first = solve_batch(params, tensions[seeds], gravity[seeds], **options)
    seed_of = (np.arange(n) // stride) * stride
    start = first.theta[np.searchsorted(seeds, seed_of)]
    rest = np.setdiff1d(np.arange(n), seeds)
    usable = first.converged[np.searchsorted(seeds, seed_of[rest])]
    theta = np.empty((n, params.n_joints))
    conv = np.zeros(n, dtype=bool)
    unstable = np.zeros(n, dtype=bool)
    iters = np.zeros(n, dtype=np.int64)
    resid = np.full(n, np.nan)
    msgs = [""] * n

    def take(rows: npt.NDArray[np.intp], res: BatchSolveResult) -> None:
        theta[rows], conv[rows], iters[rows], resid[rows] = res.theta, res.converged, res.iterations, res.residual
        unstable[rows] = res.unstable
        for r, m in zip(rows, res.messages):
            msgs[r] = m

    take(seeds, first)
    warm_rows = rest[usable]
    if warm_rows.size:
        take(warm_rows, solve_batch(params, tensions[warm_rows], gravity[warm_rows], theta0=start[warm_rows],
                                    **options))
    cold_rows = np.concatenate([rest[~usable], warm_rows[~conv[warm_rows] | unstable[warm_rows]]])
    if cold_rows.size:
        take(cold_rows, solve_batch(params, tensions[cold_rows], gravity[cold_rows], **options))
    return BatchSolveResult(theta, conv, iters, resid, tuple(msgs), first.solver, unstable)


def replay(in_path: str | Path, params: RobotParams, out_path: str | Path | None, *,
           topics: TopicNames = TopicNames(), storage: str = "mcap",
           settings: EstimatorSettings = EstimatorSettings(), base_frame: str = "base_link",
           progress: Callable[[int, int], None] | None = None, chunk: int = 4096) -> ReplayResult:
    """Estimate every tension and measurement message of a recording; write the outputs next to the inputs.

    The new recording (``out_path``; None = do not write) holds every input
    message unchanged (except earlier outputs on the output topics, which are
    replaced and named in ``ReplayResult.replaced``) plus, for each solved
    tension message, ``joint_states``, ``tip_pose``, ``backbone`` and
    ``tip_compliance`` stamped with its header stamp and recorded at its
    recording time, and for every measured_tip_pose or measured_joint_states
    message ``estimated_tip_wrench`` and ``tip_wrench_covariance`` recorded at
    the measurement's time, as the live node publishes them (the node
    rate-limits tip_compliance; offline every estimate has one). Samples are
    solved and their outputs encoded ``chunk`` at a time while the recording
    is written, so memory stays flat in the recording's length.
    """
    est = Estimator(params, settings)
    stamps_l: list[int] = []
    times_l: list[int] = []
    inputs_l: list[FloatArray] = []                 # tensions, gravity, q_wb of each prepared sample
    measured: list[tuple[int, int, FloatArray | None, FloatArray | None, int, int]] = []
    nc, nj = params.n_cables, params.n_joints
    epoch = 0
    for key, log_time, msg in recording_messages(in_path, topics):
        now = log_time * 1e-9
        if key == "base_orientation":
            est.orientation_message(msg, now)
        elif key == "cable_tensions":
            p = est.prepare(msg, now)
            if isinstance(p, Prepared):
                if p.reset:
                    epoch = len(stamps_l)
                stamps_l.append(p.stamp)
                times_l.append(log_time)
                inputs_l.append(np.concatenate([p.load.tensions, np.asarray(p.load.gravity), p.orientation]))
        else:
            try:
                stamp, tip, theta_m = est.convert_measurement(msg, "tip" if key == "measured_tip_pose" else "joints",
                                                              now)
            except RejectedInput:
                continue                                       # counted by the estimator
            measured.append((log_time, stamp, tip, theta_m, len(stamps_l), epoch))
    n = len(stamps_l)
    stamps = np.array(stamps_l, dtype=np.int64)
    times = np.array(times_l, dtype=np.int64)
    inputs = np.array(inputs_l).reshape(n, nc + 7)
    del stamps_l, times_l, inputs_l
    T, G, Q = inputs[:, :nc], inputs[:, nc:nc + 3], inputs[:, nc + 3:]
    theta = np.full((n, nj), np.nan)
    converged = np.zeros(n, dtype=bool)
    unstable = np.zeros(n, dtype=bool)
    tips = np.full((n, 3), np.nan)
    for a in range(0, n, chunk):                    # in chunks: the batched solver's arrays stay small
        rows = slice(a, min(a + chunk, n))
        batch = solve_recording(params, T[rows], G[rows], settings)
        ok = batch.converged
        theta[rows][ok] = batch.theta[ok]
        converged[rows], unstable[rows] = ok, batch.unstable & ok
        if ok.any():
            tips[rows][ok] = chain_frames(params, batch.theta[ok]).tip
    for i in np.flatnonzero(~converged):
        est.reject(Rejection.NO_EQUILIBRIUM, times[i] * 1e-9)
    for i in np.flatnonzero(converged):
        est.counts.add("estimated", times[i] * 1e-9)
    wrenches = _wrenches(est, params, settings, measured, stamps, converged, T, G)
    n_written, replaced = 0, ()
    if out_path is not None:
        ts = jazzy_typestore()
        names = ([*CDR_TYPES, "tip_compliance"] if converged.any() else []) + \
            (["estimated_tip_wrench", "tip_wrench_covariance"] if wrenches else [])   # only topics with messages
        out_topics = [(topics.absolute(k), OUTPUT_TOPICS[k]) for k in names]
        outputs = heapq.merge(_tension_outputs(ts, params, stamps, times, theta, converged, T, G, base_frame, chunk),
                              _wrench_outputs(ts, wrenches, base_frame, first=len(names) - 2),
                              key=lambda item: (item[0], item[1]))
        n_written, replaced = write_recording(in_path, out_path, out_topics, outputs, storage=storage,
                                              progress=progress, replace=[topics.absolute(k) for k in OUTPUT_TOPICS])
    return ReplayResult(stamps, theta, tips, converged, Q, dict(est.rejections.totals), n_written, unstable,
                        dict(est.counts.totals), tuple(replaced))


def _tension_outputs(ts, params: RobotParams, stamps: npt.NDArray[np.int64], times: npt.NDArray[np.int64],
                     theta: FloatArray, converged: npt.NDArray[np.bool_], T: FloatArray, G: FloatArray,
                     base_frame: str, chunk: int) -> Iterator[tuple[int, int, bytes]]:
    """joint_states, tip_pose, backbone and tip_compliance (topic indices 0-3) of every solved sample,
    in recording order, encoded a chunk at a time."""
    ok = np.flatnonzero(converged)
    encoder = None
    for a in range(0, ok.size, chunk):
        rows = ok[a:a + chunk]
        frames = chain_frames(params, theta[rows])
        quats = matrix_to_quaternion(frames.rotations)
        backbone = np.concatenate([np.zeros((rows.size, 1, 3)), frames.positions, frames.tip[:, None, :]], axis=1)
        path_q = np.concatenate([np.tile([0.0, 0.0, 0.0, 1.0], (rows.size, 1, 1)), quats, quats[:, -1:, :]], axis=1)
        if encoder is None:
            encoder = OutputEncoder(ts, make_estimate(params, theta[rows[0]], int(stamps[rows[0]])), base_frame)
        data = encoder.encode(stamps[rows], theta[rows], backbone, path_q)
        C = tip_compliance(params, Load(T[rows], G[rows], params.mu), theta[rows], frames=frames)
        streams = [data[key] for key in CDR_TYPES] + [encode_matrices(ts, C, MATRIX_LABELS["tip_compliance"])]
        for j, r in enumerate(rows):
            t = int(times[r])
            for k, stream in enumerate(streams):
                yield t, k, stream[j]


def _wrench_outputs(ts, wrenches: list[tuple[int, MeasuredForce]], base_frame: str,
                    first: int) -> Iterator[tuple[int, int, bytes]]:
    """estimated_tip_wrench and tip_wrench_covariance (topic indices ``first``, ``first + 1``)."""
    if not wrenches:
        return
    types = messages.rosbags_types(ts)
    cov = encode_matrices(ts, np.array([f.covariance for _, f in wrenches]), MATRIX_LABELS["tip_wrench_covariance"])
    for (t, f), c in zip(wrenches, cov):
        yield t, first, bytes(ts.serialize_cdr(messages.tip_wrench(types, f.stamp, base_frame, f.force),
                                               OUTPUT_TOPICS["estimated_tip_wrench"]))
        yield t, first + 1, c


def _wrenches(est: Estimator, params: RobotParams, settings: EstimatorSettings, measured: list, stamps: npt.NDArray,
              converged: npt.NDArray[np.bool_], T: FloatArray, G: FloatArray) -> list[tuple[int, MeasuredForce]]:
    """The force estimates of the measurements, paired as live: solved samples of their timeline before them."""
    paired, rows, times = [], [], []
    for log_time, stamp, tip, theta_m, k, epoch in measured:
        candidates = epoch + np.flatnonzero(converged[epoch:k])
        status, j = classify_measurement(stamp, tip, theta_m, stamps[candidates], n_joints=params.n_joints,
                                         sigma_tip=settings.measured_tip_sigma,
                                         sigma_theta=settings.measured_theta_sigma,
                                         max_age=settings.max_measurement_age)
        if status is not None:
            est.reject(FORCE_REJECTIONS[status], log_time * 1e-9)
            continue
        paired.append((stamp, tip, theta_m))
        rows.append(candidates[j])
        times.append(log_time)
    if not paired:
        return []
    idx = np.asarray(rows)
    forces = estimate_measured_forces(params, T[idx], G[idx], paired, sigma_tip=settings.measured_tip_sigma,
                                      sigma_theta=settings.measured_theta_sigma, solver=settings.solver)
    done = []
    for f, t in zip(forces, times):
        if f.status is ForceStatus.ESTIMATED:
            est.counts.add("wrenches", t * 1e-9)
            done.append((t, f))
        else:
            est.reject(FORCE_REJECTIONS[f.status], t * 1e-9)
    return done


def measured_samples(path: str | Path, params: RobotParams, topics: TopicNames = TopicNames()
                     ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, dict[str, int]]:
    """The measured equilibria of a recording, for a diagnosis.

    Each tension message is paired with its orientation by the estimator; a
    measured tip or angle counts for the tension message with the same stamp.
    Returns tensions (n, n_cables), q_wb (n, 4), tips (n, 3) and angles
    (n, n_joints) (NaN = not measured), and the rejections by key.
    """
    est = Estimator(params)
    prepared: dict[int, Prepared] = {}
    tips: dict[int, FloatArray] = {}
    thetas: dict[int, FloatArray] = {}
    for key, log_time, msg in recording_messages(path, topics):
        now = log_time * 1e-9
        try:
            if key == "base_orientation":
                est.orientation_message(msg, now)
            elif key == "cable_tensions":
                p = est.prepare(msg, now)
                if isinstance(p, Prepared):
                    prepared[p.stamp] = p
            else:
                stamp, tip, row = est.convert_measurement(msg, "tip" if key == "measured_tip_pose" else "joints",
                                                          now)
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
