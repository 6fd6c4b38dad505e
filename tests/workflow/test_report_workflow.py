"""The analysis part of the workflow on config/test.yaml in a temporary folder: statistics tables, figures,
the self-contained HTML report and its PDF, reproducible reruns and Snakemake's own --report."""
from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from report_html import Doc, cell_text

REPO = Path(__file__).resolve().parents[2]
SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))
TEST_CONFIG = REPO / "config" / "test.yaml"
REPORT_DIR = Path("reports") / "test"          # report.name = test
STATS = ("friedman", "pairwise", "bootstrap", "rate", "verdicts", "theory_vs_simulation", "table7")
SECTIONS = ["verdicts", "setup", "figures", "table7", "method", "verdict-details"]
KEYS = ("study", "comparison", "trajectory", "omega_r1_dps", "imu_model", "K", "measure", "claim", "verdict")


def smk(workdir, *args, check=True):
    cmd = [SNAKEMAKE, "-s", str(REPO / "Snakefile"), "--directory", str(workdir), "--configfile", str(TEST_CONFIG),
           *args]
    return subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, check=check)


@pytest.fixture
def wd(tiny_study):
    """The session's finished run of config/test.yaml, snakemake --cores 2 (tests/conftest.py); read-only."""
    return tiny_study


def _plan():
    from crmsim import config, pipeline, report
    cfg = config.load_config(TEST_CONFIG)
    return report.figure_plan({s: pipeline.study_plan(cfg, s) for s in cfg["studies"]})


def test_stats_tables_are_written_and_tidy(wd):
    for name in STATS:
        df = pd.read_parquet(wd / "results" / "stats" / f"{name}.parquet")
        assert len(df) > 0 and {"study", "comparison"} <= set(df.columns), name
    v = pd.read_parquet(wd / "results" / "stats" / "verdicts.parquet")
    assert set(v.verdict) <= {"yes", "no", "equivalent", "undecided", "n/a"}
    assert set(v.loc[v.claim == "rate_above_20dps_hardly_matters", "study"]) == {"same_k"}
    t = pd.read_parquet(wd / "results" / "stats" / "theory_vs_simulation.parquet")
    assert set(t.trajectory) == {"stationary"}
    assert (wd / "logs" / "benchmarks" / "stats.tsv").exists() and (wd / "logs" / "stats.log").exists()


def test_figures_png_and_pdf_without_warnings(wd):
    plan = _plan()
    for f in plan:
        for ext in ("png", "pdf"):
            p = wd / REPORT_DIR / "figures" / f"{f['stem']}.{ext}"
            assert p.stat().st_size > 1000, p
    log = (wd / "logs" / "figures.log").read_text()
    assert f"{len(plan)} figures, 0 warnings" in log, log
    assert "WARNING" not in log


def test_html_report_complete_and_self_contained(wd):
    html = (wd / REPORT_DIR / "report.html").read_text(encoding="utf-8")
    doc = Doc(html)
    assert doc.sections == SECTIONS
    assert doc.h2[:5] == ["1. Verdicts", "2. Study set-up", "3. Figures",
                          "4. The paper's Table 7 against our ballistic runs", "5. Method"]
    plan = _plan()
    assert doc.figures == [f"fig-{f['stem']}" for f in plan]
    assert len(doc.imgs) == len(plan)
    assert all(src.startswith("data:image/png;base64,") for src in doc.imgs)
    assert "http://" not in html and "https://" not in html and "<link" not in html
    for needle in ("crmsim workflow test", "config digest", "numba", "snakemake", "Diverged runs",
                   "stationary trajectory only", '<tr data-quantity="roll">', "0.318"):
        assert needle in html, needle


def test_html_verdict_table_equals_parquet(wd):
    v = pd.read_parquet(wd / "results" / "stats" / "verdicts.parquet")
    expected = [{**{k.lower().replace("_", "-"): cell_text(r[k]) for k in KEYS}, "reason": r["reason"]}
                for r in v.to_dict("records")]
    doc = Doc((wd / REPORT_DIR / "report.html").read_text(encoding="utf-8"))
    assert doc.rows == expected
    strip = [{k: x for k, x in e.items() if k != "reason"} for e in expected]
    assert sorted(json.dumps(c, sort_keys=True) for c in doc.cells) == sorted(json.dumps(c, sort_keys=True)
                                                                                 for c in strip)


def test_pdf_pages_and_text(wd):
    pypdf = pytest.importorskip("pypdf")
    pdf = pypdf.PdfReader(str(wd / REPORT_DIR / "report.pdf"))
    assert 8 <= len(pdf.pages) <= 40
    text = " ".join(p.extract_text() for p in pdf.pages)
    for needle in ("1. Verdicts", "2. Study set-up", "3. Figures", "Table 7", "5. Method", "Appendix A",
                   "K = 2 or 3 best", "K in [", "Figure 1."):
        assert needle in text, needle
    log = (wd / "logs" / "report.log").read_text()
    assert "PDF by weasyprint" in log


def _digests(wd):
    files = [wd / REPORT_DIR / "report.html", wd / REPORT_DIR / "report.pdf"]
    files += sorted((wd / REPORT_DIR / "figures").iterdir())
    files += [wd / "results" / "stats" / f"{n}.parquet" for n in STATS]
    return {str(f.relative_to(wd)): hashlib.sha256(f.read_bytes()).hexdigest() for f in files}


def test_rerun_of_the_analysis_is_byte_identical(tiny_study_copy):
    wd = tiny_study_copy
    before = _digests(wd)
    r = smk(wd, "--cores", "2", "--forcerun", "stats", "figures", "report")
    assert "rule report" in r.stdout + r.stderr or "report" in r.stdout + r.stderr
    assert _digests(wd) == before
    r = smk(wd, "--cores", "2", "-n")
    assert "Nothing to be done" in r.stdout + r.stderr


def test_snakemake_report(tiny_study_copy):
    wd = tiny_study_copy
    out = wd / "reports" / "snakemake-report.html"
    smk(wd, "--report", str(out.relative_to(wd)))
    text = out.read_text(errors="replace")
    assert out.stat().st_size > 100_000
    for f in _plan():
        assert f"{f['stem']}.png" in text, f["stem"]
