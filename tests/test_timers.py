"""Exclusive wall-clock phases (``fdpetsc.timers``), on a clock the test advances."""
import pytest

from fdpetsc import timers as timers_module
from fdpetsc.timers import PHASES, Timers


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


@pytest.fixture
def clock(monkeypatch):
    c = Clock()
    monkeypatch.setattr(timers_module.time, "perf_counter", c)
    return c


def test_a_nested_section_counts_for_its_own_phase_only(clock):
    timers = Timers()
    with timers.section("linear_solve"):
        clock.now += 2.0
        with timers.section("step_limits"):
            clock.now += 3.0
            with timers.section("contact_evaluation"):
                clock.now += 1.0
            clock.now += 0.5
        clock.now += 0.25
    s = timers.seconds
    assert s["contact_evaluation"] == 1.0
    assert s["step_limits"] == 3.5
    assert s["linear_solve"] == 2.25
    assert timers.summary()["total"] == 6.75  # the three phases, nothing counted twice


def test_a_section_left_by_an_exception_is_counted_and_closed(clock):
    timers = Timers()
    with pytest.raises(FloatingPointError):
        with timers.section("assembly"):
            with timers.section("contact_evaluation"):
                clock.now += 1.0
                raise FloatingPointError
    with timers.section("output"):
        clock.now += 2.0
    s = timers.seconds
    assert s["contact_evaluation"] == 1.0 and s["assembly"] == 0.0
    assert s["output"] == 2.0  # not nested in the sections the exception left
    assert set(PHASES) <= set(timers.summary())
