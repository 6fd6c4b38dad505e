"""crmsim._jit: kernels load from numba's cache without readying numba's compiler, and nothing else changes.

Each check runs in fresh interpreters (the import state of a workflow job) on a private numba cache: a
first process compiles, a second loads what the first stored.
"""
import os
import subprocess
import sys
import textwrap

# A crmsim kernel that allocates (numba's runtime must be set up to load it) and one numba function of
# other code, both cached.
MODULE = '''
import math

import numba
import numpy as np

from crmsim._jit import njit


@njit
def kernel(n):
    out = np.empty(n)
    for i in range(n):
        out[i] = math.sin(0.1 * i) * math.sqrt(i + 1.0)
    return out


@numba.njit(cache=True)
def other(n):
    return np.arange(n) * 0.5
'''

LOAD = '''
import math
import sys
sys.path.insert(0, sys.argv[1])
import numpy as np
import cachedmod

READY = ("numba.np.arraymath", "numba.typed.typeddict", "scipy.linalg")
values = cachedmod.kernel(50)
print("kernel hits", sum(cachedmod.kernel.stats.cache_hits.values()))
# the reference in Python's math (libm, as the kernel calls it), not numpy's own vectorised sine
print("kernel bits", values.tobytes().hex()[:64], values.tobytes() == np.array(
    [math.sin(0.1 * i) * math.sqrt(i + 1.0) for i in range(50)]).tobytes())
print("compiler readied", [m for m in READY if m in sys.modules])
halves = cachedmod.other(4)
print("other hits", sum(cachedmod.other.stats.cache_hits.values()), halves.tolist())
print("compiler readied", [m for m in READY if m in sys.modules])

import numba
from numba.typed import List


@numba.njit
def dot_and_list(a, b):
    items = List()
    items.append(np.dot(a, b).sum())
    return items[0]


a = np.arange(12.0).reshape(3, 4) / 7.0
b = np.linspace(-1.0, 2.0, 4)
print("compiles", abs(dot_and_list(a, b) - (a @ b).sum()) < 1e-12)
'''


def _run(code: str, *args, env: dict) -> list[str]:
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(code), *args], capture_output=True, text=True,
                          env=env)
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout.strip().splitlines()


def test_cached_kernels_load_without_the_compiler_and_other_code_loads_as_before(tmp_path):
    (tmp_path / "cachedmod.py").write_text(MODULE)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    first = _run(LOAD, str(tmp_path), env=env)          # compiles both functions and stores them
    second = _run(LOAD, str(tmp_path), env=env)         # loads them
    assert first[0] == "kernel hits 0" and second[0] == "kernel hits 1"
    # the loaded kernel returns what the compiled one did, and what Python's math computes, to the bit
    assert second[1] == first[1] and second[1].endswith(" True")
    # loading a crmsim kernel imported none of what numba needs to compile ...
    assert second[2] == "compiler readied []"
    # ... while a cached numba function of other code loads as numba loads it (its compiler readied first)
    assert second[3] == "other hits 1 [0.0, 0.5, 1.0, 1.5]"
    assert "numba.np.arraymath" in second[4] and "numba.typed.typeddict" in second[4]
    # and the process can still compile anything numba can (BLAS for np.dot, typed containers)
    assert second[5] == "compiles True"


def test_a_workflow_job_running_the_kernels_imports_no_compiler():
    """The single-run path on the session's numba cache (a first process loads or compiles the kernels,
    the second only loads): no numba implementation module, no scipy.linalg."""
    code = """
        import sys
        from crmsim import imu, platform, run, trajectory
        truth = run.build_truth(trajectory.load_trajectory("ballistic"), platform.make_scheme("crm", 60, k=2),
                                1000.0, 0.05)
        run.navigate_draw(truth, imu.draw_imu(imu.load_imu_spec("paper_table1"), 3, 1))
        print(len(truth.dth), [m for m in ("numba.np.arraymath", "numba.typed.typeddict", "scipy.linalg")
                               if m in sys.modules])
    """
    _run(code, env=dict(os.environ))
    assert _run(code, env=dict(os.environ)) == ["50 []"]


def test_a_kernel_makes_its_cache_when_first_used_not_at_import(tmp_path):
    """Importing the kernel modules makes none of their caches (each looks up and tries its folder); the
    first call makes the called kernel's own, in the kernels' folder, and the next process loads from it."""
    (tmp_path / "cachedmod.py").write_text(MODULE)
    code = """
        import sys
        sys.path.insert(0, sys.argv[1])
        import numba
        import cachedmod
        from crmsim import _jit
        from crmsim.kernels import lanes, truth
        made = lambda d: object.__getattribute__(d._cache, "_made") is not None
        kernels = [v for m in (lanes, truth) for v in vars(m).values()
                   if isinstance(v, numba.core.dispatcher.Dispatcher)]
        print(len(kernels) > 20, sum(map(made, kernels)), made(cachedmod.kernel))
        cachedmod.kernel(5)
        print(made(cachedmod.kernel), cachedmod.kernel._cache.cache_path.startswith(_jit.KERNEL_CACHE_DIR + "/"),
              sum(cachedmod.kernel.stats.cache_hits.values()))
    """
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    assert _run(code, str(tmp_path), env=env) == ["True 0 False", "True True 0"]     # compiled and stored
    assert _run(code, str(tmp_path), env=env) == ["True 0 False", "True True 1"]     # loaded


PAUSE = '''
import gc

import numba
import numpy as np
from numba.core import event

from crmsim._jit import njit

starts = []


class Probe(event.Listener):
    """Registered after crmsim's listener, so it sees each compile once crmsim's has acted on it."""

    def on_start(self, e):
        starts.append((e.data["dispatcher"].py_func.__name__, gc.isenabled()))

    def on_end(self, e):
        pass


event.register("numba:compile", Probe())


@njit(cache=False)
def inner(x):
    return np.sin(x) * 2.0 + x ** 2


@njit(cache=False)
def kernel(n):
    out = np.empty(n)
    for i in range(n):
        out[i] = inner(0.1 * i)
    return out


@numba.njit
def other(n):
    return np.cumsum(np.arange(n) * 0.5)


@njit(cache=False)
def wrong(x):
    return x.no_such_attribute


def compiled(call, names):
    starts.clear()
    call()
    return [s for s in starts if s[0] in names], gc.isenabled()


print("kernel", *compiled(lambda: kernel(8), ("kernel", "inner")))
print("other", *compiled(lambda: other(8), ("other",)))
try:
    wrong(1.0)
except numba.core.errors.TypingError:
    print("error", gc.isenabled())
gc.disable()


@njit(cache=False)
def later(n):
    return n + 1


later(1)
print("left off", gc.isenabled())
'''


def test_kernels_compile_with_the_collector_paused_and_it_resumes_after():
    # Paused through the kernel's compile and its callee's, not for other code's numba function; on
    # again after a compile, a failed one too; and left off where the caller had turned it off.
    lines = _run(PAUSE, env=dict(os.environ))
    assert lines == ["kernel [('kernel', False), ('inner', False)] True",
                     "other [('other', True)] True", "error True", "left off False"], lines
