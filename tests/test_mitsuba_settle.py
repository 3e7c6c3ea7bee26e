"""Mitsuba's settle(): no timed render while its thread pool still spins."""


def test_renders_wait_for_mitsubas_thread_pool(monkeypatch):
    """settle() returns at once when Mitsuba has not rendered, and otherwise waits until SETTLE_SECONDS have
    passed since its last render (its thread pool spins for a while and would slow the next renderer)."""
    import time

    from fredholm.adapters import mitsuba

    monkeypatch.setattr(mitsuba, "_LAST_END", -float("inf"))
    t0 = time.perf_counter()
    mitsuba.settle()
    assert time.perf_counter() - t0 < 0.05
    monkeypatch.setattr(mitsuba, "_LAST_END", time.perf_counter())
    mitsuba.settle()
    assert time.perf_counter() - mitsuba._LAST_END >= mitsuba.SETTLE_SECONDS
