"""Ahead-of-time compilation (crmsim.warmup): the synthetic truth the lane kernel is compiled for has the
types a real truth has, so the compiled code is the code every run loads; the groups compile in parallel."""
import numba
import pytest

from crmsim import platform, run, trajectory, warmup

ARRAYS = ("att", "vel", "pos", "enc", "dth", "dv")


@pytest.mark.parametrize("name", ["stationary", "ballistic"])
def test_synthetic_truth_has_the_types_of_a_real_one(name):
    real = run.build_truth(trajectory.load_trajectory(name), platform.make_scheme("crm", 60, k=2), 1000.0, 0.05)
    fake = warmup._synthetic_truth()
    for a in ARRAYS:
        assert numba.typeof(getattr(fake, a)) == numba.typeof(getattr(real, a)), a
    assert type(fake.rate_hz) is type(real.rate_hz) and fake.earth == real.earth


def test_compile_all_in_parallel_reports_every_group():
    took = warmup.compile_all(processes=2)
    assert set(took) == set(warmup.GROUPS)
    assert all(isinstance(s, float) and s >= 0.0 for s in took.values())


def test_a_failing_group_process_is_an_error(monkeypatch):
    # the child runs `python -m crmsim.warmup NAME`: an unknown group fails there, and the parent says which
    monkeypatch.setattr(warmup, "GROUPS", {"lanes": lambda: 0.0, "no_such_group": lambda: 0.0})
    with pytest.raises(RuntimeError, match="no_such_group"):
        warmup.compile_all(processes=2)
