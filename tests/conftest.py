import os
import shutil
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
# One numba cache for the whole session, set before anything imports numba: the kernels this process
# compiles are the ones every workflow, CLI and SLURM subprocess of the tests then loads (the SLURM test
# exports it to its jobs, as docs/cluster.md asks a user to). An exported NUMBA_CACHE_DIR is kept.
os.environ.setdefault("NUMBA_CACHE_DIR", str(REPO / ".numba_cache"))

from crmsim import imu, trajectory  # after NUMBA_CACHE_DIR
from session_runs import once_per_session

SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))


def pytest_sessionstart(session):
    """With pytest-xdist (`make test` runs two workers), compile the kernels once, before the workers
    start: the kernel groups in parallel (crmsim.warmup), instead of every worker compiling everything."""
    if hasattr(session.config, "workerinput") or not getattr(session.config.option, "numprocesses", None):
        return
    from crmsim import warmup

    warmup.compile_all(processes=2)


#: Modules whose tests run Snakemake studies (tens of seconds each): those reading the shared tiny study,
#: and those with studies of their own.
_ON_TINY_STUDY = ("tests/workflow/test_workflow.py", "tests/workflow/test_report_workflow.py")
_OWN_STUDIES = ("tests/workflow/test_sequential_workflow.py", "tests/workflow/test_design_workflow.py",
                "tests/workflow/test_beyond_workflow.py")


def pytest_collection_modifyitems(session, config, items):
    """With workers, the studies first and the short tests last, so that the end of the run is short tests,
    which the workers steal from each other, not one study that leaves the other worker idle.

    pytest-xdist's worksteal hands the first half of the list to one worker and the rest to the other:
    the tests on the shared tiny study open the first half and the studies of their own open the second,
    so neither worker starts by waiting for the tiny study the other is running.  The order of the tests
    within a module is kept."""
    if not hasattr(config, "workerinput"):        # the workers' collections are what xdist schedules
        return

    def module(item):
        return item.nodeid.split("::", 1)[0]

    tiny = [i for i in items if module(i) in _ON_TINY_STUDY]
    own = [i for i in items if module(i) in _OWN_STUDIES]
    rest = [i for i in items if module(i) not in _ON_TINY_STUDY + _OWN_STUDIES]
    cut = max(0, len(items) // 2 - len(tiny))
    items[:] = tiny + rest[:cut] + own + rest[cut:]


TEST_CONFIG = REPO / "config" / "test.yaml"


@pytest.fixture(scope="session")
def bias_only_spec():
    """Closed-form case of docs/corrections.md: 24 deg/h and 2 mg on every S2 axis, nothing else."""
    return imu.parse_imu_spec({"gyro": {"bias_dph": [24, 24, 24]}, "accel": {"bias_mg": [2, 2, 2]}})


@pytest.fixture(scope="session")
def stationary():
    return trajectory.load_trajectory("stationary")


@pytest.fixture(scope="session")
def tiny_study(tmp_path_factory):
    """config/test.yaml through the whole workflow once (`snakemake --cores 2` in an empty folder), shared
    by every test of tests/workflow/ that reads a finished run (:func:`once_per_session`).
    Read-only: a test that runs Snakemake in it again (other than a dry run) takes `tiny_study_copy`."""
    return once_per_session(tmp_path_factory, "tiny_study", lambda wd: [
        SNAKEMAKE, "-s", str(REPO / "Snakefile"), "--directory", str(wd), "--cores", "2",
        "--configfile", str(TEST_CONFIG)])


@pytest.fixture
def tiny_study_copy(tiny_study, tmp_path):
    """A private copy of the finished tiny study (Snakemake's metadata included, times kept)."""
    wd = tmp_path / "tiny_study"
    shutil.copytree(tiny_study, wd, symlinks=True)
    return wd


@pytest.fixture(scope="session")
def as_before_0_4():
    """Rewrite a runs file (in place, or to ``dst``) as crmsim < 0.4 wrote it: IMU columns without units."""
    import pyarrow.parquet as pq

    old = {new: before for before, new in imu.UNITLESS_COLUMNS.items()}

    def rewrite(src, dst=None):
        table = pq.read_table(src)
        dst = src if dst is None else dst
        pq.write_table(table.rename_columns([old.get(c, c) for c in table.column_names]), dst)
        return dst

    return rewrite
