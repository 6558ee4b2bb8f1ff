"""benchmarks/bench_events.py's synthetic takes: valid BVH with the events they claim, which
detect_events finds in the scripted jump (its events are known by construction)."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import keyposes

BENCH = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_events.py"
pytestmark = pytest.mark.skipif(not BENCH.is_file(), reason="benchmarks/ not present")


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("_bench_events", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_synthetic_takes_have_their_events(bench):
    for make in (bench.bouncing_ball, bench.pendulum, bench.scripted_jump):
        anim, events = make()
        assert isinstance(anim, keyposes.Animation)
        assert events.size >= 5 and np.all((events > 0) & (events < anim.n_frames - 1))


def test_ball_contacts_and_apexes(bench):
    anim, events = bench.bouncing_ball()
    y = anim.positions[:, 0, 1]
    low = [f for f in events if y[f] <= min(y[f - 1], y[f + 1])]
    high = [f for f in events if y[f] >= max(y[f - 1], y[f + 1])]
    assert len(low) == 5 and len(high) == 6  # the inner contacts and every apex
    assert sorted(low + high) == events.tolist()


def test_detect_events_finds_the_scripted_jump(bench):
    anim, events = bench.scripted_jump()
    ev = keyposes.detect_events(anim, feet=["LeftFoot", "RightFoot"], hands=[])
    crouch, takeoff, apex, land, absorb = events
    assert abs(ev["liftoff"][0] - takeoff) <= 3 and ev["liftoff"].size == 1
    assert abs(ev["contact"][0] - land) <= 3 and ev["contact"].size == 1
    assert np.abs(ev["apex"] - apex).min() <= 1
    assert np.abs(ev["lowest"] - crouch).min() <= 1 and np.abs(ev["lowest"] - absorb).min() <= 1


def test_rows_at_toy_size(bench):
    anim, events = bench.scripted_jump()
    rows = bench._rows("jump", anim, events, 2, [("translation", {"mode": "translation"})],
                       (0.1,))
    assert [r[2] for r in rows] == ["uniform diagram", "gain diagram", "even spacing",
                                    "speed minima"]
    for *_, scores, _secs in rows:
        (p, r), = scores
        assert 0 <= p <= 1 and 0 <= r <= 1
