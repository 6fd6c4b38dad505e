"""crmsim._jit: numba's array functions imported without scipy.linalg, and nothing broken by it."""
import subprocess
import sys
import textwrap


def _fresh_python(code: str) -> str:
    """stdout of ``code`` run in a fresh interpreter (the import state of a workflow job)."""
    done = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          check=True)
    return done.stdout.strip()


def test_a_process_running_a_kernel_does_not_import_scipy_linalg_and_can_still_use_it():
    out = _fresh_python("""
        import sys
        import numpy as np
        from crmsim.kernels.geo import radii
        rm, rn = radii(0.7)                      # a kernel: numba initialises its compiler context
        import numba.np.arraymath
        print("linalg before:", "scipy.linalg" in sys.modules, "blas flag:", numba.np.arraymath._HAVE_BLAS)
        print("finders left:", sum(type(f).__name__ == "_HideScipyLinalg" for f in sys.meta_path))
        import scipy.linalg                      # imports as usual afterwards
        import numba

        @numba.njit
        def dot(a, b):
            return np.dot(a, b)                  # numba looks for BLAS again here, and finds it

        @numba.njit
        def correlate(a, b):
            return np.correlate(a, b)            # the one use of the flag: a compiled loop instead of BLAS

        a = np.arange(12.0).reshape(3, 4) / 7.0
        b = np.linspace(-1.0, 2.0, 4)
        print("dot ok:", np.allclose(dot(a, b), a @ b, rtol=1e-15, atol=0))
        print("correlate ok:", np.allclose(correlate(b, b[:2]), np.correlate(b, b[:2]), rtol=1e-15, atol=0))
        print("radii:", rm > 6.3e6 and rn > rm)
    """)
    assert out.splitlines() == ["linalg before: False blas flag: False", "finders left: 0", "dot ok: True",
                                "correlate ok: True", "radii: True"]


def test_nothing_is_hidden_where_scipy_linalg_is_imported_first():
    out = _fresh_python("""
        import scipy.linalg
        import crmsim._jit
        import numba.np.arraymath
        print(numba.np.arraymath._HAVE_BLAS)
    """)
    assert out == "True"
