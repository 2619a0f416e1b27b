"""The node's tension callback in-process: CPU per message of the real node, without the executor or DDS.

    python benchmarks/callback.py [--messages 3000] [--outputs tip_pose|all] [--pause 0] [--repeat 3]

Makes the estimator node (12-link robot) on a context of its own, marks the chosen outputs as subscribed,
and hands its tension callback the CDR bytes of tension messages one after another (a slow sweep of the
tensions, stamps 1 ms apart), as the executor would; prints the process CPU time per message (median of the
repeats) and the node's own per-stage means. ``--pause`` [s] sleeps between messages (the node idles between
messages on a robot, and this machine's processor comes back slower from a longer idle). ``--compiled-only``
times, in the same rhythm, only the compiled pieces a message needs (the tension reader, the engine's solve
from the cold start, the tip pose packed into kept bytes): the least any Python around them could cost, to
set beside the callback's figure (no stamp rules, pairing, counters, history or publish). ``--bytecodes``
counts instead of timing: the Python bytecodes and calls a message takes (each message after a 1 ms pause,
so none waits behind another, as at 1 kHz), in total and by function. Unlike a time, that count is the same
on every run and under any load: the measure of the Python work per message to compare builds by on this
noisy machine (the compiled calls count as one call each, whatever they cost). The same script runs
against any build of the package (the one the interpreter imports), so two builds are compared by running
it with each environment's Python, alternately.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

ROOT = Path(__file__).resolve().parent.parent


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--messages", type=int, default=3000)
    ap.add_argument("--outputs", default="tip_pose", choices=("tip_pose", "all"))
    ap.add_argument("--pause", type=float, default=0.0, help="[s] between messages")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--config", default=str(ROOT / "msg_examples" / "config" / "experiment_12link.yaml"))
    ap.add_argument("--compiled-only", action="store_true",
                    help="time only the compiled reader, solve and tip packing a message needs (no node)")
    ap.add_argument("--bytecodes", action="store_true",
                    help="count the Python bytecodes and calls of each message instead of timing (--messages of "
                         "them, after as many untraced)")
    args = ap.parse_args(argv)
    if args.compiled_only:
        return _compiled_only(args)
    from snake_statics_core.io.config import read_parameter_file
    from snake_statics_ros.node import SnakeStaticsNode
    _, values = read_parameter_file(args.config)
    values["publish_markers"] = False
    context = Context()
    rclpy.init(context=context, domain_id=199)
    node = SnakeStaticsNode(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
    wanted = {"tip_pose"} if args.outputs == "tip_pose" else {"joint_states", "tip_pose", "backbone",
                                                              "tip_pose_with_covariance"}
    node._subscribed = lambda now=None: frozenset(wanted)  # as if these had subscribers (no discovery here)
    node._wanted = frozenset(wanted)
    payloads = _payloads(args.messages)
    if args.bytecodes:
        _count_bytecodes(node, payloads)
        node.destroy_node()
        rclpy.shutdown(context=context)
        return 0
    per_message = []
    offset = 0
    for _ in range(args.repeat):
        t0 = time.process_time()
        for data in payloads:
            node._on_tensions(_restamped(data, offset))
            offset += 1
            if args.pause:
                time.sleep(args.pause)
        per_message.append((time.process_time() - t0) / len(payloads))
    totals, count = node._stages
    stages = {name: 1e6 * t / max(count, 1) for name, t in zip(("take", "validate_pair", "solve", "covariance_estimate",
                                                                 "encode", "publish"), totals)}
    print(f"node callback in-process, {args.messages} messages x {args.repeat}, outputs {sorted(wanted)}, pause "
          f"{args.pause:g} s: {1e6 * statistics.median(per_message):.1f} us CPU a message (runs: "
          + ", ".join(f"{1e6 * v:.1f}" for v in per_message) + ")")
    print("  stages [us]: " + ", ".join(f"{k} {v:.1f}" for k, v in stages.items()))
    node.destroy_node()
    rclpy.shutdown(context=context)
    return 0


def _count_bytecodes(node: object, payloads: list[bytes], top: int = 25) -> None:
    """Print the Python bytecodes and calls per message of the node's tension callback (see the module notes):
    the payloads once untraced (the first calls make what is kept), then each traced after a 1 ms pause."""
    import sys
    from collections import Counter

    ops: Counter[str] = Counter()
    calls: Counter[str] = Counter()
    here = str(Path(__file__).resolve())

    def tracer(frame, event, arg):                  # the global trace: every Python frame the callback runs
        if frame.f_code.co_filename == here:          # (this script's stand-in for the subscriber lookup)
            return None
        key = f"{Path(frame.f_code.co_filename).name}:{frame.f_code.co_name}"
        if event == "call":
            frame.f_trace_opcodes = True
            calls[key] += 1
        elif event == "opcode":
            ops[key] += 1
        return tracer

    n = len(payloads)
    for k, data in enumerate(payloads):
        node._on_tensions(_restamped(data, k))
        time.sleep(0.001)
    for k, data in enumerate(payloads):
        message = _restamped(data, n + k)
        time.sleep(0.001)
        sys.settrace(tracer)
        try:
            node._on_tensions(message)
        finally:
            sys.settrace(None)
    print(f"node callback, {n} messages traced (each after a 1 ms pause): {sum(ops.values()) / n:.0f} Python "
          f"bytecodes and {sum(calls.values()) / n:.1f} Python calls a message; by function (bytecodes, calls):")
    for key, count in ops.most_common(top):
        print(f"  {count / n:7.1f} {calls[key] / n:5.1f}  {key}")


def _payloads(n: int) -> list[bytes]:
    """CDR bytes of n tension messages: a slow sweep of the tensions, stamps 1 ms apart."""
    msg = JointState()
    msg.name = ["cable_1", "cable_2", "cable_3", "cable_4"]
    out = []
    for i in range(n):
        s = i / n
        msg.effort = [0.98 + 2.0 * s, 0.98, 0.98 + s, 1.96 + 2.0 * (1 - s)]
        msg.header.stamp.sec, msg.header.stamp.nanosec = 1000 + i // 1000, (i % 1000) * 1_000_000
        out.append(bytes(serialize_message(msg)))
    return out


def _compiled_only(args: argparse.Namespace) -> int:
    """The compiled pieces of one message alone, in the callback's rhythm (see the module notes)."""
    import struct

    from snake_statics_core import native
    from snake_statics_core.io import cdrread
    from snake_statics_core.io.config import load_robot_params
    from snake_statics_core.model.limits import MAX_TENSION
    from snake_statics_core.model.equations import block_spans
    from snake_statics_core.solvers.newton import _settings
    from snake_statics_core.solvers.options import DEFAULT_OPTIONS

    params = load_robot_params(Path(args.config))
    nj, nc = params.n_joints, params.n_cables
    settings, engine = _settings(DEFAULT_OPTIONS), params.engine
    g = np.array([[0.0, 0.0, -9.81]])
    wire = tuple(f"cable_{k}".encode() for k in range(1, nc + 1))
    (b0, b1, _), (p0, p1, _) = block_spans(nj)["backbone"], block_spans(nj)["path"]
    pose = struct.Struct("<iI7d")
    out = bytearray(4 + pose.size)
    payloads = _payloads(args.messages)
    per_message = []
    for r in range(args.repeat):
        t0 = time.process_time()
        for data in payloads:
            T = np.empty((1, nc))
            sec, nanosec = cdrread.tensions(data, wire, MAX_TENSION, T[0])
            theta, outcomes, blocks = np.empty((1, nj)), np.empty(1, dtype=native.OUTCOME), native.new_blocks(1, nj)
            native.solve(engine, settings, T, g, None, None, 0.0, theta, outcomes, blocks, True)
            pose.pack_into(out, 4, sec, nanosec, *blocks[0, b1 - 3:b1].tolist(), *blocks[0, p1 - 4:p1].tolist())
            bytes(out)
            if args.pause:
                time.sleep(args.pause)
        per_message.append((time.process_time() - t0) / len(payloads))
    idle = []
    for r in range(args.repeat):            # the rhythm alone: what the pauses cost the process (sleep's own CPU)
        t0 = time.process_time()
        for _ in payloads:
            if args.pause:
                time.sleep(args.pause)
        idle.append((time.process_time() - t0) / len(payloads))
    print(f"compiled pieces only (reader, solve, tip packing), {args.messages} messages x {args.repeat}, pause "
          f"{args.pause:g} s: {1e6 * statistics.median(per_message):.1f} us CPU a message (runs: "
          + ", ".join(f"{1e6 * v:.1f}" for v in per_message) + f"); the pauses alone: "
          f"{1e6 * statistics.median(idle):.1f} us")
    return 0


def _restamped(data: bytes, k: int) -> bytes:
    """The message with a stamp of its own (k ms after 1000 s), so that no repeat is a duplicate."""
    buf = bytearray(data)
    sec, nsec = divmod(1_000_000_000_000 + k * 1_000_000, 1_000_000_000)
    buf[4:12] = np.array([sec], "<i4").tobytes() + np.array([nsec], "<u4").tobytes()
    return bytes(buf)


if __name__ == "__main__":
    raise SystemExit(main())
