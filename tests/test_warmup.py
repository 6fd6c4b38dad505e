"""Ahead-of-time compilation (crmsim.warmup): the synthetic truth the lane kernel is compiled for has the
types a real truth has, so the compiled code is the code every run loads; the groups compile in parallel."""
import fcntl
import os
import subprocess
import sys
import time

import numba
import pytest

from crmsim import _jit, platform, run, trajectory, warmup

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


def test_a_warm_cache_loads_the_groups_here_without_starting_interpreters(monkeypatch):
    warmup.compile_all(processes=2)                 # cold: compiled in processes of their own; warm: loaded
    assert warmup.lanes_cached()

    def no_process(name, **kwargs):
        raise AssertionError(f"started an interpreter for the {name} group")

    monkeypatch.setattr(warmup, "_group_process", no_process)
    took = warmup.compile_all(processes=2)
    assert set(took) == set(warmup.GROUPS) and all(s >= 0.0 for s in took.values())


def test_a_failing_group_process_is_an_error(monkeypatch):
    # the child runs `python -m crmsim.warmup NAME`: an unknown group fails there, and the parent says which
    # (a cold lane kernel is what sends the groups to interpreters of their own)
    monkeypatch.setattr(warmup, "lanes_cached", lambda: False)
    monkeypatch.setattr(warmup, "GROUPS", {"lanes": lambda: 0.0, "no_such_group": lambda: 0.0})
    with pytest.raises(RuntimeError, match="no_such_group"):
        warmup.compile_all(processes=2)


CACHED_MODULE = '''
from crmsim._jit import njit


@njit
def twice(x):
    return 2 * x
'''

PROBE = '''
import sys
sys.path.insert(0, sys.argv[1])
from cachedmod import twice
from crmsim._jit import in_cache
before = in_cache(twice, (1.0,))
twice(1.0)
hits = sum(twice.stats.cache_hits.values()) if hasattr(twice, "stats") else -1
print(before, in_cache(twice, (1.0,)), in_cache(twice, (1,)), hits)
'''


def _probe(tmp_path, **env):
    import os
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", PROBE, str(tmp_path)], capture_output=True, text=True,
                       env=dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), **env))
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout.split()


def test_in_cache_reads_numbas_own_index(tmp_path):
    (tmp_path / "cachedmod.py").write_text(CACHED_MODULE)
    # a fresh cache: not there until compiled, then there for that signature only
    assert _probe(tmp_path) == ["False", "True", "False", "0"]
    # a new process finds it before loading it, and loads it rather than compiling
    assert _probe(tmp_path) == ["True", "True", "False", "1"]
    # without numba's compiler there is nothing to look for
    assert _probe(tmp_path, NUMBA_DISABLE_JIT="1")[:3] == ["True", "True", "True"]


def test_a_cold_lane_kernel_is_compiled_by_another_process_first(monkeypatch):
    calls = []

    class Done:
        def communicate(self):
            calls.append("compiled elsewhere")
            return "0.0", None

    monkeypatch.setattr(warmup, "_lanes_ready", False)                     # restored after the test
    monkeypatch.setattr(warmup, "_group_process", lambda name: calls.append(name) or Done())
    monkeypatch.setattr("crmsim._jit.in_cache", lambda dispatcher, args: False)
    kernel = lambda *args: calls.append(("kernel", args)) or "ran"         # noqa: E731
    assert warmup.run_lanes_from_cache(kernel, 1, 2) == "ran"
    assert calls == ["lanes", "compiled elsewhere", ("kernel", (1, 2))]
    calls.clear()
    assert warmup.run_lanes_from_cache(kernel, 4) == "ran" and calls == [("kernel", (4,))]   # looked once
    monkeypatch.setattr(warmup, "_lanes_ready", False)
    monkeypatch.setattr(warmup, "_compiling_lanes", True)                  # compile_lanes: compile here
    assert warmup.run_lanes_from_cache(kernel, 3) == "ran" and calls == [("kernel", (4,)), ("kernel", (3,))]


def test_a_navigating_process_runs_the_lane_kernel_loaded_from_the_cache():
    from crmsim import imu
    from crmsim.kernels import lanes as klanes

    run.simulate(trajectory.load_trajectory("stationary"), platform.make_scheme("crm", 60, k=2),
                 imu.load_imu_spec("paper_table1"), duration=0.05)
    stats = klanes.navigate_tiles.stats
    assert sum(stats.cache_hits.values()) >= 1 and sum(stats.cache_misses.values()) == 0


def test_every_kernel_caches_in_a_folder_named_after_all_kernel_sources(tmp_path, monkeypatch):
    import shutil

    from crmsim import _jit
    from crmsim.kernels import ins, lanes, rng, truth

    for kernel in (lanes.navigate_tiles, truth.generate_truth, ins.navigate, rng.fill_normals):
        assert kernel._cache.cache_path.startswith(_jit.KERNEL_CACHE_DIR + "/"), kernel
    # a change in any kernel source, not only in the file of the function cached, names another folder
    copy = tmp_path / "crmsim"
    shutil.copytree(_jit._PACKAGE / "kernels", copy / "kernels")
    shutil.copy(_jit._PACKAGE / "_jit.py", copy / "_jit.py")
    monkeypatch.setattr(_jit, "_PACKAGE", copy)
    before = _jit._kernel_sources_digest()
    assert before in _jit.KERNEL_CACHE_DIR
    with open(copy / "kernels" / "rng.py", "a") as f:
        f.write("# one more line\n")
    assert _jit._kernel_sources_digest() != before


def test_a_lane_compile_waits_while_another_process_holds_the_lane_lock():
    # The suite's cache holds the lane kernel (compiled above), so the child only loads it: it may finish
    # only once this process has let go of the lock, and the seconds it reports include the wait.
    warmup.compile_all(processes=2)                 # the cache folder, and the lane kernel in it
    hold = 4.0
    with open(os.path.join(_jit.KERNEL_CACHE_DIR, "lanes.lock"), "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        child = subprocess.Popen([sys.executable, "-m", "crmsim.warmup", "lanes"], stdout=subprocess.PIPE,
                                 text=True)
        time.sleep(hold)
        still_waiting = child.poll() is None
    out, _ = child.communicate(timeout=120)
    assert still_waiting, "the lane compile did not wait for the lock"
    assert child.returncode == 0 and float(out.split()[-1]) >= hold - 0.5, out
