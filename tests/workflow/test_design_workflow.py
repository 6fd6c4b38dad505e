"""The design through the Snakemake workflow: the config that `crmsim design` writes, run by Snakemake
(plan, simulate per chunk, decide per round, aggregate, design), gives the command's ranking."""
import subprocess
import sys
from pathlib import Path

import pandas as pd

from crmsim import cli

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))


def test_workflow_and_command_give_the_same_ranking(tmp_path):
    out = tmp_path / "cli"
    argv = ["design", "--imu", "paper_table1", "--trajectory", "stationary", "--trajectory", "accel_decel",
            "--duration", "5", "--rate", "100", "--max-rate-dps", "90", "--max-accel-dps2", "400",
            "--rates-dps", "20,45,90", "--k", "2,3,-2,-3,1/3", "--dwell", "1", "--block", "10",
            "--max-draws", "70", "--budget-runs", "5000", "--seed", "9", "--out", str(out)]
    assert cli.main(argv) == 0
    wd = tmp_path / "wf"
    wd.mkdir()
    r = subprocess.run([SNAKEMAKE, "-s", str(REPO / "Snakefile"), "--directory", str(wd), "--cores", "2",
                        "--configfile", str(out / "design.yaml")], cwd=wd, capture_output=True, text=True,
                       stdin=subprocess.DEVNULL, check=False)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    a = pd.read_parquet(out / "ranking.parquet")
    b = pd.read_parquet(wd / "results" / "design" / "ranking.parquet")
    pd.testing.assert_frame_equal(a, b)
    assert (out / "ranking.parquet").read_bytes() == (wd / "results" / "design" / "ranking.parquet").read_bytes()
    assert (out / "recommended.txt").read_text() == (wd / "results" / "design" / "recommended.txt").read_text()
    assert (wd / "reports" / "design" / "design.html").stat().st_size > 10_000
    # the rounds the workflow ran are the command's rounds
    rounds = sorted(p.name for p in (out / "design" / "rounds").iterdir())
    assert rounds == sorted(p.name for p in (wd / "results" / "design" / "rounds").iterdir())
    assert not (wd / "reports" / "report.html").exists()          # a design config builds no paper report
