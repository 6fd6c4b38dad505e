"""Runs the tests share: made once per test session, whichever xdist worker needs them first."""
import os
import shutil
import subprocess
from pathlib import Path


def shared_temp(tmp_path_factory) -> Path:
    """The session's temporary folder that every xdist worker sees (each worker's basetemp is a folder of
    it); without xdist, the session's basetemp."""
    root = tmp_path_factory.getbasetemp()
    return root.parent if os.environ.get("PYTEST_XDIST_WORKER") else root


def write_shared(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically unless it is there already: both workers may ask at once, and
    neither may read a half-written file."""
    if not path.exists() or path.read_text() != text:
        tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, path)
    return path


def once_per_session(tmp_path_factory, name: str, command) -> Path:
    """The folder ``name`` made by ``command(folder)`` (a command line, run in that folder) once per test
    session, not once per xdist worker: the first worker to need it runs it under a lock in the session's
    shared temporary folder, the others wait for it and read the same folder.  The command's output is
    kept beside the folder, in ``<name>.log``."""
    import fcntl

    root = shared_temp(tmp_path_factory)
    wd, done = root / name, root / f"{name}.done"
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():                       # not run yet, or a run that failed: from scratch
            shutil.rmtree(wd, ignore_errors=True)
            wd.mkdir()
            r = subprocess.run(command(wd), cwd=wd, capture_output=True, text=True, stdin=subprocess.DEVNULL,
                               check=False)
            (root / f"{name}.log").write_text(r.stdout + r.stderr)
            assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
            done.write_text("finished\n")
    return wd


def session_log(tmp_path_factory, name: str) -> str:
    """The output of the command that made :func:`once_per_session`'s folder ``name``."""
    return (shared_temp(tmp_path_factory) / f"{name}.log").read_text()
