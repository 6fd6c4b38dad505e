"""What the study benchmarks share: a config written into a work folder and the `crmsim batch` command
that runs it into a fresh results folder there."""
from __future__ import annotations

import shutil
import sys
from pathlib import Path

import yaml


def batch_command(cfg: dict, work: Path, name: str, threads: int) -> tuple[list[str], Path]:
    """(the `crmsim batch` command line, its --out folder) for ``cfg`` saved as ``work/<name>.yaml``;
    an old results folder there is removed first."""
    cfg_path = work / f"{name}.yaml"
    cfg_path.write_text(yaml.safe_dump(cfg, sort_keys=False))
    out = work / "results"
    if out.exists():
        shutil.rmtree(out)
    crmsim = Path(sys.executable).with_name("crmsim")
    return [str(crmsim), "batch", str(cfg_path), "--out", str(out), "--threads", str(threads)], out
