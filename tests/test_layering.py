"""The package's layering, enforced: each module imports only from its own layer or below (top-level
imports and imports inside functions alike), the kernels only numpy, numba and each other; and the
linter's short rule set is clean."""
import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "crmsim"

#: Layers from the bottom up. A module may import from its own layer and the layers below it only.
LAYERS = [
    ("kernels", {"kernels", "_jit"}),          # _jit: the one njit decorator the kernels share
    ("simulation", {"units", "errors", "fileio", "earth", "imu", "platform", "trajectory", "metrics",
                    "run", "process", "progress", "theory", "theory_noise", "warmup"}),
    ("study", {"config", "plan", "batch", "pipeline", "preflight", "results", "budget",
               "candidates"}),
    ("statistics and report", {"selection", "verdicts", "stats", "sequential", "design_selection", "table7", "plots", "design_plots", "report",
                               "design_report",
                               "report_beyond"}),
    ("command line and API", {"__init__", "api", "cli", "batch_cli", "theory_cli", "design_cli"}),
]
RANK = {m: i for i, (_, mods) in enumerate(LAYERS) for m in mods}
#: What the kernels may import beyond each other.
KERNEL_IMPORTS = {"numpy", "numba", "math", "llvmlite", "collections"}   # collections: the records


def _module(path: Path) -> tuple[str, tuple]:
    rel = path.relative_to(SRC).with_suffix("")
    return ("kernels" if rel.parts[0] == "kernels" else rel.parts[0]), rel.parts


def _crmsim_targets(path: Path, node) -> list[str]:
    """The crmsim modules (first component below crmsim) an import node names."""
    parts = _module(path)[1]
    if isinstance(node, ast.Import):
        return [a.name.split(".")[1] for a in node.names if a.name.startswith("crmsim.")]
    if node.level == 0:
        mod = node.module or ""
        return [mod.split(".")[1]] if mod.startswith("crmsim.") else []
    package = list(parts[:-1])                         # the package the importing module sits in
    up = package[: len(package) - (node.level - 1)] if node.level > 1 else package
    full = up + (node.module.split(".") if node.module else [])
    if not full:                                       # `from . import x, y` in the top package
        return [a.name for a in node.names]
    return ["kernels" if full[0] == "kernels" else full[0]]


def _imports():
    for path in sorted(SRC.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                yield path, node


def test_every_module_has_a_layer():
    missing = sorted({_module(p)[0] for p in SRC.rglob("*.py")} - set(RANK))
    assert not missing, f"add these modules to a layer in tests/test_layering.py: {missing}"


def test_no_import_points_upward():
    bad = []
    for path, node in _imports():
        me = RANK[_module(path)[0]]
        for target in _crmsim_targets(path, node):
            if target in RANK and RANK[target] > me:
                bad.append(f"{path.relative_to(SRC)}:{node.lineno} ({LAYERS[me][0]}) imports {target} "
                           f"({LAYERS[RANK[target]][0]})")
    assert not bad, "\n".join(bad)


def test_kernels_import_only_numpy_numba_and_each_other():
    bad = []
    for path, node in _imports():
        if _module(path)[0] != "kernels":
            continue
        if isinstance(node, ast.ImportFrom) and node.level:
            if _crmsim_targets(path, node)[0] not in LAYERS[0][1]:
                bad.append(f"{path.relative_to(SRC)}:{node.lineno}")
            continue
        names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
        for n in names:
            if n.split(".")[0] not in KERNEL_IMPORTS | {"__future__"}:
                bad.append(f"{path.relative_to(SRC)}:{node.lineno} imports {n}")
    assert not bad, "\n".join(bad)


def test_the_checker_sees_an_upward_import(tmp_path):
    """The contract can fail: a simulation module importing the report is caught, in a function too."""
    fake = SRC / "run.py"
    node = ast.parse("def f():\n    from .report import build_html\n").body[0].body[0]
    assert _crmsim_targets(fake, node) == ["report"] and RANK["report"] > RANK["run"]
    node = ast.parse("from ..fileio import x\n").body[0]
    assert _crmsim_targets(SRC / "kernels" / "ins.py", node) == ["fileio"]


def test_ruff_short_rule_set_is_clean():
    ruff = shutil.which("ruff") or str(Path(sys.executable).with_name("ruff"))
    if not Path(ruff).exists():
        pytest.fail("ruff is not installed: it is in the [test] extra (pip install -e '.[test]')")
    root = SRC.parents[1]
    r = subprocess.run([ruff, "check", "--no-cache", "--select", "E9,F63,F7,F82,F401,F811,F841",
                        "src", "tests", "benchmarks"], cwd=root, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
