"""When the node publishes diagnostics and logs: fixed rate, changes at once, no floods."""

from mpteleop.ros2.reporting import StatusReporter, kind


def test_kind_drops_the_numbers_after_the_colon():
    assert kind("stale input: none for 0.52 s (> joy_timeout_s 0.5 s)") == "stale input"
    assert kind("enable button released") == "enable button released"


def test_a_steady_state_is_published_at_the_period_and_logged_once():
    r = StatusReporter(period_s=1.0)
    out = [r.update(("stale",), k * 0.02) for k in range(250)]  # 5 s of 50 Hz ticks
    assert sum(p for p, _ in out) == 5  # t = 0, 1, 2, 3, 4 s
    assert sum(log for _, log in out) == 1


def test_a_change_is_published_at_once_and_a_flapping_one_is_bounded():
    r = StatusReporter(period_s=1.0)
    r.update(("a",), 0.0)
    assert r.update(("b",), 0.3) == (True, True)  # at once
    # a state flipping every 20 ms for 2 s: at most one message per 0.1 s, logs throttled
    out = [r.update((("a",), ("b",))[k % 2], 0.5 + 0.02 * k) for k in range(100)]
    assert 10 <= sum(p for p, _ in out) <= 21
    assert sum(log for _, log in out) <= 2
    # the last state is published within min_interval_s
    r.update(("c",), 10.0)
    assert r.update(("d",), 10.05) == (False, True)
    assert r.update(("d",), 10.11)[0]
