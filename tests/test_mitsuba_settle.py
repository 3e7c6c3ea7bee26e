"""Mitsuba's settle(): no timed render while its thread pool still spins. The clock and the sleep are
replaced by a fake clock, so the test asserts how long settle() waits, not how long it took."""

import pytest

from fredholm.adapters import mitsuba


class FakeClock:
    def __init__(self, now: float):
        self.now, self.slept = now, []

    def perf_counter(self) -> float:
        return self.now

    def sleep(self, s: float) -> None:
        self.slept.append(s)
        self.now += s


@pytest.fixture
def clock(monkeypatch):
    c = FakeClock(100.0)
    monkeypatch.setattr(mitsuba.time, "perf_counter", c.perf_counter)
    monkeypatch.setattr(mitsuba.time, "sleep", c.sleep)
    return c


def test_settle_does_not_wait_without_a_mitsuba_render(clock, monkeypatch):
    monkeypatch.setattr(mitsuba, "_LAST_END", -float("inf"))
    mitsuba.settle()
    assert clock.slept == []


@pytest.mark.parametrize("since", [0.0, 0.05, mitsuba.SETTLE_SECONDS - 1e-3])
def test_settle_waits_out_the_rest_of_settle_seconds(clock, monkeypatch, since):
    """Right after a render settle() sleeps until SETTLE_SECONDS have passed since it ended."""
    monkeypatch.setattr(mitsuba, "_LAST_END", clock.now - since)
    mitsuba.settle()
    assert clock.slept == [pytest.approx(mitsuba.SETTLE_SECONDS - since)]
    assert clock.now - mitsuba._LAST_END == pytest.approx(mitsuba.SETTLE_SECONDS)


def test_settle_does_not_wait_once_settle_seconds_have_passed(clock, monkeypatch):
    monkeypatch.setattr(mitsuba, "_LAST_END", clock.now - mitsuba.SETTLE_SECONDS - 1e-3)
    mitsuba.settle()
    assert clock.slept == []
