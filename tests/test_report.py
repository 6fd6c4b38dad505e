"""crmsim.report on small synthetic studies: statistics per study role, Table 7, the figure plan,
numeric captions, the self-contained HTML (sections, embedded figures, verdict table) and the PDF."""
from __future__ import annotations

import json
import re
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from crmsim import metrics, report, stats
from report_html import Doc, cell_text

PYPDF = pytest.importorskip("pypdf")

#: log median of the final horizontal position error (m) per K: K = 4 clearly best, K in [-1, 1] bad.
LOG_MEDIAN = {-2.0: 1.0, 0.0: 3.0, 0.5: 2.2, 1.0: 2.6, 2.0: 0.8, 3.0: 0.5, 4.0: 0.0}
TIMESERIES_COLUMNS = metrics.TIMESERIES_COLUMNS
CONFIG = {
    "seed": 11, "rate_hz": 1000.0, "earth": "full", "spin": "decoupled", "error_rate_hz": 100.0,
    "timeseries_rate_hz": 10.0, "divergence_bound_m": 1e6,
    "imu_models": {"bias_only": {"spec": "bias_only", "distribution": "normal"},
                   "table1": {"spec": "paper_table1", "distribution": "normal"}},
    "report": {"name": "unit", "title": "unit-test report"},
    "studies": {
        "k_sweep": {"description": "synthetic K sweep"},
        "same_k": {"description": "synthetic same-K study"},
        "paper_schemes": {"description": "synthetic paper schemes",
                          "schemes": [{"scheme": "sins"}, {"scheme": "srm", "omega_r1_dps": [60]},
                                      {"scheme": "crm", "pairs_dps": [[120, 60], [60, 120], [60, 180]]}]},
    },
}


def _rows(study, traj, scheme, k, w1, w2, model, draws, value, duration):
    n = len(draws)
    sign = np.where(np.asarray(draws) % 2 == 0, 1.0, -1.0)
    df = pd.DataFrame({
        "study": study, "trajectory": traj, "scheme": scheme, "K": float(k), "omega_r1_dps": float(w1),
        "omega_r2_dps": float(w2), "imu_model": model, "draw": np.asarray(draws, dtype="int64"), "seed": 11,
        "run_id": [f"{study}/{traj}/{scheme}/{k:g}/{w1:g}/{w2:g}/{model}/{d}" for d in draws],
        "duration_s": duration, "timeseries": study == "paper_schemes", "status": "ok", "t_stop_s": 60.0 if traj == "stationary" else 36.5,
        "config_digest": f"digest-{model}", "crmsim_version": "0.1.0",
        "ph_final_m": value, "pU_final_m": -0.3 * value, "v3_final_mps": 0.05 * value,
        "ph_maxabs_m": 1.2 * value, "v3_maxabs_mps": 0.06 * value,
    })
    for col, scale in (("pitch_maxabs_deg", 0.002), ("roll_maxabs_deg", -0.004), ("yaw_maxabs_deg", 0.003),
                       ("vE_maxabs_mps", 0.02), ("vN_maxabs_mps", 0.04), ("vU_maxabs_mps", -0.01),
                       ("pE_maxabs_m", 0.5), ("pN_maxabs_m", 0.9), ("pU_maxabs_m", -0.3)):
        df[col] = scale * value * sign
    assert len(df) == n
    return df


def synthetic_studies(n_draws=40, seed=3):
    """Three studies shaped like the workflow's (k_sweep, same_k, paper_schemes), lognormal and paired by draw."""
    rng = np.random.default_rng(seed)
    draws = np.arange(n_draws)
    out = {}
    parts = []
    for traj, dur in (("stationary", 60.0), ("ballistic", float("nan"))):
        effect = rng.normal(0, 0.1, n_draws)
        for w1 in (30.0, 60.0):
            for k, mu in LOG_MEDIAN.items():
                v = np.exp(mu + effect + rng.normal(0, 0.05, n_draws)) * (60.0 / w1)
                parts.append(_rows("k_sweep", traj, "srm" if k == 0 else "crm", k, w1, k * w1, "bias_only", draws, v,
                                   dur))
        parts.append(_rows("k_sweep", traj, "sins", float("nan"), 0.0, 0.0, "bias_only", draws,
                           np.exp(4.0 + effect), dur))
    k = pd.concat(parts, ignore_index=True)
    k.loc[len(k) - 1, "status"] = "diverged"            # one diverged SINS run (baseline: never compared)
    out["k_sweep"] = k
    parts = []
    effect = rng.normal(0, 0.4, n_draws)
    for w1, mu in ((10.0, 2.0), (20.0, 1.0), (40.0, 0.9), (60.0, 0.95)):
        parts.append(_rows("same_k", "stationary", "crm", 2.0, w1, 2 * w1, "bias_only", draws,
                           np.exp(mu + effect + rng.normal(0, 0.1, n_draws)), 60.0))
    out["same_k"] = pd.concat(parts, ignore_index=True)
    parts = []
    effect = rng.normal(0, 0.4, n_draws)
    for scheme, w1, w2, mu in (("sins", 0.0, 0.0, 3.5), ("srm", 60.0, 0.0, 3.0), ("crm", 120.0, 60.0, 2.0),
                               ("crm", 60.0, 120.0, 1.0), ("crm", 60.0, 180.0, 0.9)):
        kk = float("nan") if scheme == "sins" else w2 / w1
        parts.append(_rows("paper_schemes", "ballistic", scheme, kk, w1, w2, "table1", draws,
                           np.exp(mu + effect + rng.normal(0, 0.1, n_draws)), float("nan")))
    out["paper_schemes"] = pd.concat(parts, ignore_index=True)
    for df in out.values():
        for c in ("study", "trajectory", "scheme", "imu_model", "status", "config_digest", "crmsim_version"):
            df[c] = df[c].astype("category")
    return out


def synthetic_timeseries(runs, n_t=31, duration=36.5):
    t = np.linspace(0.0, duration, n_t).astype(np.float32)
    size = {"sins": 50.0, "srm": 10.0, "crm": 1.0}
    frames = []
    for rid, scheme, d in zip(runs["run_id"].astype(str), runs["scheme"].astype(str), runs["draw"]):
        a = size[scheme] * (1.0 + 0.1 * d)
        cols = {c: (1e-3 * a * np.sin(t) * t / duration).astype(np.float32) for c in TIMESERIES_COLUMNS}
        cols["dv_3"] = (0.01 * a * t / duration).astype(np.float32)
        cols["dp_h"] = (a * (t / duration) ** 2).astype(np.float32)
        frames.append(pd.DataFrame({"run_id": rid, "t": t, **cols}))
    return pd.concat(frames, ignore_index=True)


@pytest.fixture(scope="module")
def studies():
    return synthetic_studies()


@pytest.fixture(scope="module")
def tables(studies):
    return report.analyse_studies(studies, CONFIG, seed=CONFIG["seed"])


@pytest.fixture(scope="module")
def built(studies, tables, tmp_path_factory):
    """Figures, HTML and PDF of the synthetic studies (built once)."""
    out = tmp_path_factory.mktemp("report")
    plan = report.figure_plan(studies)
    ts = synthetic_timeseries(studies["paper_schemes"])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        done = report.write_figures(plan, out / "figures", studies, timeseries=ts, bootstrap=tables["bootstrap"],
                                    theory=tables["theory_vs_simulation"], seed=CONFIG["seed"])
    files = {f["stem"]: out / "figures" / f"{f['stem']}.png" for f in plan}
    args = dict(title=CONFIG["report"]["title"], config=CONFIG, runs=studies, tables=tables, figures=plan,
                figure_files=files, versions={"crmsim": "0.1.0", "numpy": "x"})
    res = report.write_report(out / "report.html", out / "report.pdf", **args)
    return {"dir": out, "plan": plan, "done": done, "args": args, "res": res,
            "html": (out / "report.html").read_text(encoding="utf-8")}


# =============================================================================== HTML parsing helpers


KEYS = ("study", "comparison", "trajectory", "omega_r1_dps", "imu_model", "K", "measure", "claim", "verdict")


def expected_rows(verdicts):
    return [{**{k.lower().replace("_", "-"): cell_text(r[k]) for k in KEYS}, "reason": r["reason"]}
            for r in verdicts.to_dict("records")]


# =============================================================================== statistics


def test_tables_are_tidy_and_tagged(tables):
    assert set(tables) == set(report.STATS_TABLES)
    for name, df in tables.items():
        assert len(df) > 0, name
        assert {"study", "comparison"} <= set(df.columns), name
        assert set(df["comparison"]) <= set(report.COMPARISONS.values())


def test_each_question_uses_its_study(tables, studies):
    v = tables["verdicts"]
    rate = v[v.claim == "rate_above_20dps_hardly_matters"]
    assert set(rate.study) == {"same_k"} and len(rate) == len(stats.PRIMARY_MEASURES)
    k = v[v.claim != "rate_above_20dps_hardly_matters"]
    assert set(k.study) == {"k_sweep", "paper_schemes"}
    # k_sweep: one test per (trajectory, omega_r1, model, measure, claim)
    ks = k[k.study == "k_sweep"]
    assert len(ks) == 2 * 2 * 1 * len(stats.PRIMARY_MEASURES) * 2
    # the planted optimum is found, K = 2 / 3 are significantly worse: the answer is "no"
    main = ks[(ks.measure == "horizontal_position_final") & (ks.claim == "k2_or_k3_best")]
    assert (main.best_K == 4.0).all() and (main.verdict == "no").all()
    # K in [-1, 1] planted far worse (log medians 2.2-3.0 against 0.0): screened out at the one look -> yes
    inner = ks[(ks.measure == "horizontal_position_final") & (ks.claim == "k_in_pm1_worse")]
    assert len(inner) == 4 and (inner.verdict == "yes").all() and inner.draws_needed.isna().all()
    assert inner.selected_set.str.contains("0.5").sum() == 0
    # paper pairs: K over the printed rate pairs, SRM 60 (Table 7 only) and SINS excluded
    pw = tables["pairwise"]
    pp = pw[pw.study == "paper_schemes"]
    assert sorted(set(pp.K)) == [0.5, 2.0, 3.0]
    # rate claim: 20, 40, 60 deg/s within 10 %: beyond the default 5 % margin, inside a 20 % one
    r = tables["rate"]
    assert r.loc[r.measure == "horizontal_position_final", "rates_dps"].iloc[0] == "20, 40, 60"
    assert rate.loc[rate.measure == "horizontal_position_final", "verdict"].iloc[0] == "no"
    wide = report.analyse_studies(studies, {**CONFIG, "verdicts": {"margins": {"default": {"relative": 0.2}}}},
                                  seed=CONFIG["seed"])["verdicts"]
    wide = wide[(wide.claim == "rate_above_20dps_hardly_matters") & (wide.measure == "horizontal_position_final")]
    assert wide["verdict"].iloc[0] == "yes" and "within ±" in wide["reason"].iloc[0]
    # verdicts sorted in report order
    assert v.equals(report.sort_verdicts(v))


def test_bootstrap_holds_both_treatments(tables):
    b = tables["bootstrap"]
    assert set(b.treatment) == {"K", "omega_r1_dps"}
    rate = b[b.treatment == "omega_r1_dps"]
    assert sorted(set(rate.omega_r1_dps)) == [10.0, 20.0, 40.0, 60.0]   # every rate, below 20 too
    assert (b.n_resamples == stats.MIN_RESAMPLES).all()
    assert np.allclose(b[b.treatment == "K"].groupby(["study", "trajectory", "omega_r1_dps", "imu_model", "measure"],
                                                      dropna=False).p_best.sum(), 1.0)


def test_theory_only_on_the_stationary_trajectory(tables):
    t = tables["theory_vs_simulation"]
    assert set(t.trajectory) == {"stationary"} and set(t.study) == {"k_sweep"}
    assert set(t.measure) == set(stats.THEORY_COLUMNS)
    assert set(t.omega_r1_dps) == {30.0, 60.0}
    assert set(t.K) == set(LOG_MEDIAN)


def test_table7_signed_medians_and_paper_values(studies, tables):
    t7 = tables["table7"]
    assert len(t7) == 3 * len(report.PAPER_TABLE7)
    crm = t7[(t7.scheme_label == "CRM 60/120") & (t7.quantity == "pN")].iloc[0]
    assert crm.paper == -0.224 and crm.unit == "m"
    runs = studies["paper_schemes"]
    sel = runs[(runs.scheme == "crm") & (runs.omega_r1_dps == 60) & (runs.omega_r2_dps == 120)]
    v = sel.pN_maxabs_m.to_numpy(float)
    assert crm["median"] == pytest.approx(np.median(v)) and crm["p05"] == pytest.approx(np.quantile(v, 0.05))
    assert crm["median_abs"] == pytest.approx(np.median(np.abs(v))) and crm["n_ok"] == len(sel)
    assert set(t7.comparison) == {report.COMPARISONS["ballistic_table7"]}
    assert t7[t7.scheme_label == "SINS"].paper.isna().all()
    srm = t7[t7.scheme_label == "SRM"]
    assert (srm.n_ok == len(runs[runs.scheme == "srm"])).all()


def test_imu_specs_resolve_like_the_batch_engine():
    from crmsim import batch

    specs = report.imu_specs(CONFIG)
    for m in CONFIG["imu_models"]:
        assert repr(specs[m]) == repr(batch._spec_for(CONFIG["imu_models"], m))
        assert specs[m].distribution == "normal"


def test_number_formatting():
    assert report.num(5.4321) == "5.43" and report.num(0.012345) == "0.0123" and report.num(1234.5) == "1234"
    assert report.num(float("nan")) == "n/a" and report.num(0) == "0" and report.num(-0.5) == "-0.500"
    assert report.ci_text(5.4, 4.9, 6.0, "m") == "5.40 m [CI 4.90–6.00]"
    assert report.k_text(0) == "0 (SRM)" and report.k_text(1 / 3) == "0.333"


# =============================================================================== figures


def test_figure_plan_is_deterministic_and_json(studies):
    plan = report.figure_plan(studies)
    assert plan == report.figure_plan(studies) and json.loads(json.dumps(plan)) == plan
    kinds = [f["kind"] for f in plan]
    assert set(kinds) == set(report.FIGURE_KINDS)
    assert kinds == sorted(kinds, key=report.FIGURE_KINDS.index)
    by_stem = {f["stem"]: f for f in plan}
    assert by_stem["error_distribution_bias_only"]["omega_r1_dps"] == 60.0
    assert by_stem["rate_dependence_bias_only"]["K"] == 2.0
    assert by_stem["error_envelopes"] == {"study": "paper_schemes", "kind": "error_envelopes", "stem": "error_envelopes",
                                          "trajectory": "ballistic", "imu_model": "table1", "omega_r1_dps": 60.0,
                                          "K": 2.0}
    assert len(stems := report.figure_stems(plan)) == len(set(stems))


def test_figures_render_without_warnings(built):
    for f in built["done"]:
        assert f["warnings"] == [], f["stem"]
        png, pdf = (p for p in f["files"])
        assert png.endswith(".png") and pdf.endswith(".pdf")


def test_figures_drawn_side_by_side_are_the_same_files_in_plan_order(built, tables, studies, tmp_path):
    # three kinds, the first and last of the plan among them: each figure must depend on its spec and
    # the data only, not on what the process drew before it
    plan = built["plan"]
    picked = [plan[0]] + [f for f in plan[1:-1] if f["kind"] != plan[0]["kind"]][:1] + [plan[-1]]
    done = report.write_figures(picked, tmp_path, studies, timeseries=synthetic_timeseries(studies["paper_schemes"]),
                                bootstrap=tables["bootstrap"], theory=tables["theory_vs_simulation"],
                                seed=CONFIG["seed"], processes=2)
    assert [d["stem"] for d in done] == [f["stem"] for f in picked]
    for d in done:
        assert d["warnings"] == []
        for f in d["files"]:
            assert Path(f).read_bytes() == (built["dir"] / "figures" / Path(f).name).read_bytes(), f


def test_captions_state_the_numbers(built, tables):
    html = built["html"]
    b = tables["bootstrap"]
    row = b[(b.study == "k_sweep") & (b.treatment == "K") & (b.trajectory == "stationary") & (b.omega_r1_dps == 60)
            & (b.measure == "horizontal_position_final") & (b.K == 4.0)].iloc[0]
    assert f"best K = 4: {report.ci_text(row['median'], row.ci_low, row.ci_high, 'm')}" in html
    t = tables["theory_vs_simulation"]
    rho = t[(t.measure == "horizontal_position_final") & (t.imu_model == "bias_only") & (t.omega_r1_dps == 60)]
    assert f"Spearman ρ = {report.num(rho.spearman_rho.iloc[0], 2)}" in html
    assert "stationary trajectory only" in html


def test_a_failing_caption_stops_the_report_with_the_figure_named(built, tables, studies):
    spec = next(f for f in built["plan"] if f["kind"] == "median_heatmap")
    broken = {**tables, "bootstrap": tables["bootstrap"].drop(columns=["median"])}
    with pytest.raises(report.CaptionError, match=spec["stem"]) as info:
        report.figure_caption(spec, studies, broken)
    assert isinstance(info.value.__cause__, KeyError)
    with pytest.raises(report.CaptionError, match=built["plan"][0]["stem"]):   # the first figure's caption
        report.build_html(**{**built["args"], "tables": broken})
    with pytest.raises(report.CaptionError, match="no caption writer"):
        report.figure_caption({**spec, "kind": "unknown_kind"}, studies, tables)


def test_one_registry_entry_per_figure_kind(studies, built):
    """Every kind is one FigureKind record: plan, drawing, title, caption writer and its --report entry."""
    assert report.FIGURE_KINDS == tuple(report.FIGURES) and len(report.FIGURE_KINDS) == 6
    for name, kind in report.FIGURES.items():
        assert kind.name == name and kind.title and kind.category == "Figures" and kind.subcategory
        assert kind.report_caption.endswith("\n") and len(kind.report_caption) > 100, name
        assert all(callable(f) for f in (kind.plan, kind.draw, kind.caption)), name
    spec = next(f for f in built["plan"] if f["kind"] == "median_heatmap")
    assert report.figure_title(spec) == "Median over (K, ω_r1): bias_only"
    assert report.figure_title({"kind": "error_envelopes", "imu_model": "table1"}) == "SINS, SRM and CRM error envelopes"
    with pytest.raises(ValueError, match="registered twice"):
        report.register(report.FIGURES["median_heatmap"])
    with pytest.raises(ValueError, match="unknown kind"):
        report.make_figure({**spec, "kind": "unknown_kind"}, studies)


# =============================================================================== HTML


def test_html_sections_in_order_and_self_contained(built):
    doc = Doc(built["html"])
    assert doc.sections == ["verdicts", "setup", "figures", "table7", "method", "verdict-details"]
    assert doc.external == []
    assert len(doc.imgs) == len(built["plan"]) > 0
    for src in doc.imgs:
        assert src.startswith("data:image/png;base64,")
    assert doc.figures == [f"fig-{f['stem']}" for f in built["plan"]]
    assert not re.search(r"\b(19|20)\d\d-\d\d-\d\d[T ]\d\d:\d\d", built["html"])     # no wall-clock time


def test_html_verdict_table_equals_the_verdicts(built, tables):
    doc = Doc(built["html"])
    exp = expected_rows(tables["verdicts"])
    assert doc.rows == exp
    cells = sorted(json.dumps(c, sort_keys=True) for c in doc.cells)
    assert cells == sorted(json.dumps({k: v for k, v in r.items() if k != "reason"}, sort_keys=True) for r in exp)


def test_html_says_no_plainly(built):
    html = built["html"]
    assert '<h3>K = 2 or 3 best: <span class="verdict v-no">mostly no</span></h3>' in html
    assert "<li>K at fixed omega_r1, bias_only: no in 4 of 4 groups; best K: 4 (4×)</li>" in html
    assert "the best K (smallest mean) is 2 or 3 in 1 and is not in 4" in html
    assert "Each decided verdict holds with probability ≥ 95 %" in html
    assert "partly" not in html


def test_html_setup_counts_and_versions(built, studies):
    html = built["html"]
    for name, runs in studies.items():
        assert f"<td>{name}</td>" in html
        assert f'<td class="num">{len(runs)}</td>' in html
    assert "digest-bias_only" in html and "0.1.0" in html
    assert "<th>numpy</th><td>x</td>" in html
    # the one diverged run: counted in the study row and listed
    assert "<tr><td>k_sweep</td><td>ballistic</td><td>bias_only</td><td>sins</td>" in html
    n = len(studies["k_sweep"])
    assert f'<td class="num">{n}</td><td class="num">{n - 1}</td><td class="num">1</td>' in html


def test_html_is_reproducible(built):
    assert report.build_html(**built["args"]) == built["html"]


def test_table7_side_by_side(built):
    html = built["html"]
    assert '<tr data-quantity="pN">' in html and "18.119" in html and "-0.224" in html
    for label, unit, *_ in report.PAPER_TABLE7.values():
        assert f"<td>{label}</td><td>{unit}</td>" in html
    ratios = {r["quantity"]: r for r in report.table7_ratios(built["args"]["tables"]["table7"])}
    assert ratios["pN"]["paper"] == "81"                # 18.119 / 0.224
    assert f"δP_N 81× against {ratios['pN']['ours']}×" in html


# =============================================================================== PDF


def test_pdf_pages_and_text(built):
    assert built["res"]["pdf_engine"].startswith("weasyprint")
    pdf = PYPDF.PdfReader(str(built["dir"] / "report.pdf"))
    assert 6 <= len(pdf.pages) <= 30
    text = " ".join(p.extract_text() for p in pdf.pages)
    for needle in ("1. Verdicts", "2. Study set-up", "3. Figures", "Table 7", "5. Method", "Appendix A",
                   "K = 2 or 3 best"):
        assert needle in text, needle
    assert "page 1 of" in text
    # the same HTML gives the same PDF bytes
    again = built["dir"] / "again.pdf"
    report.write_pdf(built["html"], again)
    assert again.read_bytes() == (built["dir"] / "report.pdf").read_bytes()


def test_pdf_fallback_without_weasyprint(built, tmp_path, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_weasyprint(name, *args, **kwargs):
        if name == "weasyprint":
            raise ImportError("weasyprint hidden by the test")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_weasyprint)
    out = tmp_path / "fallback.pdf"
    assert report.write_pdf(built["html"], out) == "matplotlib"
    pdf = PYPDF.PdfReader(str(out))
    assert len(pdf.pages) >= len(built["plan"]) + 1
    text = " ".join(p.extract_text() for p in pdf.pages)
    assert "Verdicts" in text and "Figure 1." in text


# =============================================================================== workflow wiring


def test_analysis_files_wiring(studies):
    files = report.AnalysisFiles(CONFIG, studies, "reports/unit")
    assert files.studies == ["k_sweep", "same_k", "paper_schemes"]
    assert files.targets(None) == ["reports/unit/report.html", "reports/unit/report.pdf"]
    assert set(files.stats_outputs()) == set(report.STATS_TABLES)
    inputs = files.report_inputs(None)
    assert {f"figure_{s}" for s in report.figure_stems(files.figures)} <= set(inputs)
    assert files.figures_inputs(None)["timeseries"] == "results/paper_schemes/timeseries.parquet"
    params = json.loads(files.stats_params(None))
    assert set(params["config"]["imu_models"]) == {"bias_only", "table1"}
    assert list(params["config"]["studies"]) == ["paper_schemes"]
    assert params["config"]["verdicts"] == {} and params["config"]["max_draws"] == {}
    drawn = {**CONFIG, "studies": {s: {**st, "draws": 7} for s, st in CONFIG["studies"].items()},
             "verdicts": {"alpha": 0.01}}
    params = json.loads(report.AnalysisFiles(drawn, studies, "reports/unit").stats_params(None))
    assert params["config"]["max_draws"] == {"k_sweep": 7, "same_k": 7, "paper_schemes": 7}
    assert params["config"]["verdicts"] == {"alpha": 0.01}
    assert files.report_params(None) == files.report_params(None)
    other = report.AnalysisFiles({**CONFIG, "studies": {"reversal": {}}}, {"reversal": studies["k_sweep"]}, "reports/x")
    assert other.studies == [] and other.targets(None) == [] and other.figures == []


def test_figure_outputs_come_from_the_registry(studies, tmp_path):
    """The figures rule's outputs: one report()-marked PNG list per kind, its caption text written to a file."""
    files = report.AnalysisFiles(CONFIG, studies, "reports/unit")

    def fake_report(value, caption=None, category=None, subcategory=None):
        return {"files": value, "caption": caption, "category": category, "subcategory": subcategory}

    outputs = files.figure_outputs(fake_report, caption_dir=str(tmp_path / "captions"))
    assert list(outputs) == list(report.FIGURE_KINDS)
    for name, out in outputs.items():
        kind = report.FIGURES[name]
        assert out["files"] == files.figure_files(name, "png") and out["files"]
        assert (out["category"], out["subcategory"]) == (kind.category, kind.subcategory)
        assert out["caption"] == str(tmp_path / "captions" / f"{name}.rst")
        assert (tmp_path / "captions" / f"{name}.rst").read_text(encoding="utf-8") == kind.report_caption
    mtime = (tmp_path / "captions" / "median_heatmap.rst").stat().st_mtime_ns
    files.figure_outputs(fake_report, caption_dir=str(tmp_path / "captions"))     # unchanged text: not rewritten
    assert (tmp_path / "captions" / "median_heatmap.rst").stat().st_mtime_ns == mtime


def test_theory_rms_columns_beside_the_simulated_rms(studies, tables):
    """The absolute comparison: simulated RMS recomputed here from the runs, theory RMS with noise >= without."""
    tvs = tables["theory_vs_simulation"]
    main = tvs[tvs["measure"].astype(str) == report.MAIN_MEASURE]
    assert len(main) and main[report.RMS_COLUMNS].notna().all().all()
    runs = studies["k_sweep"]
    for r in main.itertuples():
        sel = runs[(runs.trajectory.astype(str) == "stationary") & (runs.K == r.K) & (runs.omega_r1_dps == r.omega_r1_dps)]
        assert r.simulated_rms_m == pytest.approx(float(np.sqrt((sel.ph_final_m.astype(float) ** 2).mean())))
        assert r.simulated_rms_low_m <= r.simulated_rms_m <= r.simulated_rms_high_m
        assert r.theory_rms_m >= r.theory_rms_constants_m > 0
    other = tvs[tvs["measure"].astype(str) != report.MAIN_MEASURE]
    assert other["theory_rms_m"].isna().all()
