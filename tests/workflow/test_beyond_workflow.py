"""The beyond-the-paper studies through the workflow (config/test_beyond.yaml): reversal and budget report."""
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
CONFIG = REPO / "config" / "test_beyond.yaml"


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    wd = tmp_path_factory.mktemp("wf_beyond")
    subprocess.run([SNAKEMAKE, "-s", str(REPO / "Snakefile"), "--directory", str(wd), "--cores", "2",
                    "--configfile", str(CONFIG)], cwd=wd, check=True, capture_output=True, text=True)
    return wd


def test_beyond_report_sections_and_embedded_figures(workdir):
    html = (workdir / "reports" / "test_beyond" / "beyond.html").read_text()
    for heading in ("Study set-up", "Continuous vs reversing CRM", "Error budget", "The two methods side by side",
                    "Method"):
        assert heading in html
    imgs = re.findall(r"<img src='([^']*)'", html)
    assert len(imgs) >= 3 and all(i.startswith("data:image/png;base64,") for i in imgs)
    assert "gyro_scale_factor_roll_drift" in html          # the theory's verdict on the reversal
    from pypdf import PdfReader
    pdf = PdfReader(str(workdir / "reports" / "test_beyond" / "beyond.pdf"))
    text = "".join(p.extract_text() for p in pdf.pages)
    assert 2 <= len(pdf.pages) <= 12 and "Error budget" in text


def test_reversal_halves_the_roll_error_at_60dps(workdir):
    runs = pd.read_parquet(workdir / "results" / "reversal" / "runs.parquet")
    med = runs.assign(roll=runs.roll_maxabs_deg.abs()).groupby(["scheme", "omega_r1_dps"], observed=True).roll.median()
    # 24 s at 60 deg/s is four 6-s dwells: the reversing roll error stays at one dwell's drift
    assert med[("crm_reversing", 60.0)] < 0.3 * med[("crm", 60.0)]


def test_budget_methods_agree_in_the_horizontal_channel(workdir):
    from crmsim import budget, config
    cfg = config.load_config(CONFIG)
    runs = pd.read_parquet(workdir / "results" / "budget" / "runs.parquet")
    total, terms = budget.select_runs(runs, cfg["studies"]["budget"]["budget"])
    cmp = budget.compare(budget.one_at_a_time(total, terms, n_boot=100), budget.regression(total, n_boot=50))
    h = cmp[(cmp.channel == "horizontal") & cmp.term.isin(["bias", "scale_factor", "installation"])]
    assert len(h) == 6 and (h.difference.abs() <= 3 * h.se + 0.03).all()
