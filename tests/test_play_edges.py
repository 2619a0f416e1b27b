"""``play`` at the edges of its pace: a rate no clock can hold is one line naming it; long waits never overflow."""

from __future__ import annotations

import pytest

rclpy = pytest.importorskip("rclpy")

from snake_statics_ros.cli import main  # noqa: E402

from .conftest import ROOT  # noqa: E402
from .ros_harness import Harness  # noqa: E402

RECORDING = ROOT / "msg_examples" / "recordings" / "turning_base"


@pytest.mark.parametrize("rate", ["1e-300", "1e-7", "0", "-1", "nan", "5e-324"])
def test_a_rate_too_slow_for_any_clock_is_one_error_line(rate, capsys):
    code = main(["play", str(RECORDING), "--rate", rate, "--wait", "0"])
    err = capsys.readouterr().err
    assert code == 1 and err.startswith("error: --rate must be at least 1e-06") and err.count("\n") == 1, err


def test_the_slowest_rate_waits_in_steps_that_a_clock_can_hold(monkeypatch):
    """Two messages a day apart at the slowest rate: 8.64e10 s between them, waited in steps time.sleep
    takes (a single sleep of that overflows)."""
    from snake_statics_ros import player as module
    from snake_statics_ros.player import MIN_RATE, Player, RecordedMessage

    class Clock:
        now = 0.0

        @classmethod
        def monotonic(cls) -> float:
            return cls.now

    monkeypatch.setattr(module, "time", Clock)
    waits: list[float] = []

    def wait(seconds: float) -> None:
        waits.append(seconds)
        Clock.now += seconds

    from rclpy.serialization import serialize_message
    from std_msgs.msg import Empty
    data = serialize_message(Empty())
    h = Harness(None, [])
    try:
        day = 86_400 * 10**9
        msgs = [RecordedMessage(0, "/tick", "std_msgs/msg/Empty", data),
                RecordedMessage(day, "/tick", "std_msgs/msg/Empty", data)]
        assert Player(h.peer, msgs, rate=MIN_RATE, clock=False).run(wait=wait) == 2
    finally:
        h.close()
    assert sum(waits) == pytest.approx(86_400 / MIN_RATE) and max(waits) <= 1e6
