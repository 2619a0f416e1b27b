"""Write msg_examples/: example messages, recordings and the paper's measured data.

Run from the repository root: python scripts/make_examples.py
Everything is made by the project's own code from the paper's robots and
published numbers (Hu et al., Robotics 2023), so it can be regenerated.
"""

from __future__ import annotations

import csv
import math
import shutil
from pathlib import Path

import numpy as np
import yaml

from snake_statics_core.model import paper_data
from snake_statics_core.io import messages as M
from snake_statics_core.io.bag import jazzy_typestore, write_messages
from snake_statics_core.app.estimator import Estimator, EstimatorSettings

ROOT = Path(__file__).resolve().parent.parent / "msg_examples"
T0 = 1_700_000_000 * 10**9          # recordings start at a fixed, plausible epoch time [ns]
TENSION_RATE = 20.0                 # [Hz]
ORIENTATION_RATE = 10.0             # [Hz]
HOLD, MOVE = 1.0, 2.0               # [s] at each payload, between payloads
GROUND, CEILING = paper_data.MOUNTINGS["ground"], paper_data.MOUNTINGS["ceiling"]


def _sweep_profile() -> tuple[np.ndarray, np.ndarray, list[tuple[int, int]]]:
    """Tensions (n, 4) at TENSION_RATE through Table 3's then Table 4's payloads.

    Returns the tensions, the times [s] and, for each Table 3 experiment,
    (experiment index, sample index at the middle of its hold).
    """
    payloads = [np.array(t) for t in paper_data.TABLE3_TENSIONS + paper_data.TABLE4_TENSIONS]
    dt = 1.0 / TENSION_RATE
    rows, marks = [], []
    prev = np.array([0.98, 0.98, 0.98, 0.98])
    for i, target in enumerate(payloads):
        for k in range(int(MOVE * TENSION_RATE)):
            rows.append(prev + (target - prev) * (k + 1) / (MOVE * TENSION_RATE))
        start = len(rows)
        rows.extend([target] * int(HOLD * TENSION_RATE))
        if i < len(paper_data.TABLE3_TENSIONS):
            marks.append((i, start + int(HOLD * TENSION_RATE) // 2))
        prev = target
    tensions = np.array(rows)
    return tensions, np.arange(len(rows)) * dt, marks


def _measured(mounting: str, experiment: int) -> tuple[np.ndarray, np.ndarray]:
    """Table 3's measured tip [m] and angles [rad] (even joints; odd not measured)."""
    row = paper_data.TABLE3[experiment][f"{mounting}_exp"]
    theta = np.full(11, np.nan)
    theta[1::2] = np.radians(row[:5])
    return np.array(row[5:]) / 1000.0, theta


def sweep(mounting: str, out: Path, types) -> int:
    q = GROUND if mounting == "ground" else CEILING
    tensions, times, marks = _sweep_profile()
    items = []
    n_orient = int(times[-1] * ORIENTATION_RATE) + 2
    for k in range(n_orient):
        t = T0 + int(round(k / ORIENTATION_RATE * 1e9)) - 1_000_000        # 1 ms before the tensions
        items.append(("base_orientation", t, M.orientation(types, t, np.array(q))))
    for tension, time_s in zip(tensions, times):
        t = T0 + int(round(time_s * 1e9))
        items.append(("cable_tensions", t, M.tensions(types, t, tension)))
    for experiment, index in marks:
        t = T0 + int(round(times[index] * 1e9))
        tip, theta = _measured(mounting, experiment)
        items.append(("measured_tip_pose", t, M.measured_tip(types, t, tip)))
        items.append(("measured_joint_states", t, M.measured_joints(types, t, theta)))
    return write_messages(out, items)


def turning_base(out: Path, types, duration: float = 30.0) -> int:
    """Constant tensions (Table 3, experiment 2); the base turns about x from ground- to wall- to
    ceiling-mounted (0 -> 90 -> 180 deg) at a constant rate."""
    tension = np.array(paper_data.TABLE3_TENSIONS[1])
    items = []
    imu_rate = 50.0
    for k in range(int(duration * imu_rate) + 1):
        t = T0 + int(round(k / imu_rate * 1e9))
        angle = math.pi * k / (duration * imu_rate)
        q = np.array([math.sin(angle / 2), 0.0, 0.0, math.cos(angle / 2)])
        items.append(("base_orientation", t, M.orientation(types, t, q)))
    for k in range(int(duration * TENSION_RATE)):
        t = T0 + int(round(k / TENSION_RATE * 1e9)) + 5_000_000
        items.append(("cable_tensions", t, M.tensions(types, t, tension)))
    return write_messages(out, items)


def measured_csv(path: Path) -> int:
    """Table 3's six measured equilibria (both mountings) as a measured-data CSV."""
    header = (["stamp"] + [f"tension_{j}" for j in range(1, 5)] + ["qx", "qy", "qz", "qw", "tip_x", "tip_y", "tip_z"]
              + [f"theta_{k}" for k in range(1, 12)])
    rows = []
    for m_i, mounting in enumerate(("ground", "ceiling")):
        q = GROUND if mounting == "ground" else CEILING
        for e, tension in enumerate(paper_data.TABLE3_TENSIONS):
            tip, theta = _measured(mounting, e)
            rows.append([f"{1 + 3 * m_i + e}.0"] + [repr(t) for t in tension] + [repr(float(v)) for v in q]
                        + [repr(float(v)) for v in tip] + ["" if np.isnan(v) else repr(float(v)) for v in theta])
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
    return len(rows)


TWO_SEGMENT = ROOT / "config" / "two_segment_12link.yaml"
#: The two-segment robot's pretension [N] on every cable and its bends: (cables pulled, to [N]), held in turn.
TWO_SEGMENT_PRETENSION = 0.5
TWO_SEGMENT_BENDS = (((4,), 3.0), ((4, 6), 2.5), ((2, 8), 2.0), ((1, 5), 2.5), ((), 0.0))


def _two_segment_profile() -> tuple[np.ndarray, np.ndarray]:
    """Tensions (n, 8) at TENSION_RATE [N] and their times [s]: from the pretension, each bend of
    TWO_SEGMENT_BENDS reached in MOVE and held for HOLD."""
    rows = []
    prev = np.full(8, TWO_SEGMENT_PRETENSION)
    for cables, value in TWO_SEGMENT_BENDS:
        target = np.full(8, TWO_SEGMENT_PRETENSION)
        target[[j - 1 for j in cables]] = value
        for k in range(int(MOVE * TENSION_RATE)):
            rows.append(prev + (target - prev) * (k + 1) / (MOVE * TENSION_RATE))
        rows.extend([target] * int(HOLD * TENSION_RATE))
        prev = target
    return np.array(rows), np.arange(len(rows)) / TENSION_RATE


def two_segment_sweep(out: Path, types) -> int:
    """The two-segment robot, ground-mounted, through TWO_SEGMENT_BENDS: each segment bent on its own, then
    both (an S and a C), then released."""
    tensions, times = _two_segment_profile()
    items = []
    for k in range(int(times[-1] * ORIENTATION_RATE) + 2):
        t = T0 + int(round(k / ORIENTATION_RATE * 1e9)) - 1_000_000        # 1 ms before the tensions
        items.append(("base_orientation", t, M.orientation(types, t, np.array(GROUND))))
    for tension, time_s in zip(tensions, times):
        t = T0 + int(round(time_s * 1e9))
        items.append(("cable_tensions", t, M.tensions(types, t, tension)))
    return write_messages(out, items)


def two_segment_simulated_csv(path: Path, rows: int = 40, noise: float = 2e-4, seed: int = 7) -> int:
    """A measured-data CSV of the two-segment robot made by the model itself: random tensions (0.3-3 N) at
    random base orientations within 60 deg of upright, the model's tips plus ``noise`` [m] of Gaussian noise
    per axis (seed ``seed``); no joint angles. What a diagnosis of it should find: nothing beyond noise."""
    from snake_statics_core.io.config import load_robot_params
    from snake_statics_core.model.kinematics import chain_frames
    from snake_statics_core.model.loads import batch_inputs
    from snake_statics_core.solvers import solve_batch
    params = load_robot_params(TWO_SEGMENT)
    rng = np.random.default_rng(seed)
    tensions = rng.uniform(0.3, 3.0, (rows, params.n_cables))
    axis = rng.normal(size=(rows, 3))
    axis[:, 2] = 0.0
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    angle = rng.uniform(0.0, math.radians(60.0), rows)
    q = np.column_stack([axis * np.sin(angle / 2)[:, None], np.cos(angle / 2)])
    T, g = batch_inputs(params, tensions, q)
    res = solve_batch(params, T, g)
    if not res.converged.all():
        raise RuntimeError("the two-segment example: a sample did not converge")
    tips = chain_frames(params, res.theta).tip + rng.normal(0.0, noise, (rows, 3))
    header = (["stamp"] + [f"tension_{j}" for j in range(1, params.n_cables + 1)] + ["qx", "qy", "qz", "qw", "tip_x",
                                                                                     "tip_y", "tip_z"])
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for i in range(rows):
            w.writerow([f"{i + 1}.0"] + [repr(float(v)) for v in tensions[i]] + [repr(float(v)) for v in q[i]]
                       + [repr(float(v)) for v in tips[i]])
    return rows


def _to_plain(msg) -> object:
    """A rosbags message as the plain YAML that `ros2 topic pub` takes."""
    if hasattr(msg, "__dataclass_fields__"):
        return {k: _to_plain(getattr(msg, k)) for k in msg.__dataclass_fields__ if not k.startswith("__")}
    if isinstance(msg, np.ndarray):
        return [float(v) for v in msg]
    if isinstance(msg, (list, tuple)):
        return [_to_plain(v) for v in msg]
    if isinstance(msg, (np.floating, float)):
        return float(msg)
    return msg


def example_messages(out: Path, types) -> list[Path]:
    """One YAML example of every message type the node reads and writes (Table 3, experiment 1)."""
    params = paper_data.experiment_robot()
    stamp = T0
    tension = np.array(paper_data.TABLE3_TENSIONS[0])
    # the estimate of this tension message, by the pipeline the node and the replay run
    est = Estimator(params, EstimatorSettings(tension_stddev=0.01)).tension_message(M.tensions(types, stamp, tension)).estimate
    examples = {
        "cable_tensions": ("sensor_msgs/msg/JointState", M.tensions(types, stamp, tension)),
        "base_orientation": ("sensor_msgs/msg/Imu", M.orientation(types, stamp, np.array(GROUND))),
        "joint_states": ("sensor_msgs/msg/JointState", M.joint_state(types, est, "base_link")),
        "tip_pose": ("geometry_msgs/msg/PoseStamped", M.tip_pose(types, est, "base_link")),
        "backbone": ("nav_msgs/msg/Path", M.backbone(types, est, "base_link")),
        "tip_pose_with_covariance": ("geometry_msgs/msg/PoseWithCovarianceStamped",
                                     M.tip_pose_with_covariance(types, est, "base_link")),
        "measured_tip_pose": ("geometry_msgs/msg/PoseStamped",
                              M.measured_tip(types, stamp, _measured("ground", 0)[0])),
        "measured_joint_states": ("sensor_msgs/msg/JointState",
                                  M.measured_joints(types, stamp, _measured("ground", 0)[1])),
    }
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for topic, (msgtype, msg) in examples.items():
        path = out / f"{topic}.yaml"
        text = (f"# {msgtype} on '{topic}' (Table 3, experiment 1, ground-mounted).\n"
                f"# ros2 topic pub --once /{topic} {msgtype} \"$(cat {path.relative_to(ROOT.parent)})\"\n")
        path.write_text(text + yaml.safe_dump(_to_plain(msg), sort_keys=False, width=100), encoding="utf-8")
        written.append(path)
    return written


def main() -> None:
    ts = jazzy_typestore()
    types = M.rosbags_types(ts)
    rec = ROOT / "recordings"
    shutil.rmtree(rec, ignore_errors=True)
    rec.mkdir(parents=True)
    print("sweep_ground:", sweep("ground", rec / "sweep_ground", types), "messages")
    print("sweep_ceiling:", sweep("ceiling", rec / "sweep_ceiling", types), "messages")
    print("turning_base:", turning_base(rec / "turning_base", types), "messages")
    print("two_segment_sweep:", two_segment_sweep(rec / "two_segment_sweep", types), "messages")
    print("measured/paper_table3.csv:", measured_csv(ROOT / "measured" / "paper_table3.csv"), "rows")
    print("measured/two_segment_simulated.csv:",
          two_segment_simulated_csv(ROOT / "measured" / "two_segment_simulated.csv"), "rows")
    print("messages/:", len(example_messages(ROOT / "messages", types)), "files")


if __name__ == "__main__":
    main()
