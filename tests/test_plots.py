"""crmsim.plots: every figure renders without warnings, with units on its axes, and saves reproducibly."""
from __future__ import annotations

import re
import warnings

import numpy as np
import pandas as pd
import pytest

from crmsim import plots, stats

UNIT = re.compile(r"\(.+\)")
LOG_MEDIANS = {-1.0: 2.5, 0.0: 5.0, 0.5: 2.0, 1.0: 2.6, 2.0: 0.6, 3.0: 0.0, 4.0: 0.1}
TS_COLUMNS = ("phi_E", "phi_N", "phi_U", "d_pitch", "d_roll", "d_yaw", "dv_E", "dv_N", "dv_U", "dv_3",
              "dp_E", "dp_N", "dp_U", "dp_h", "dp_3")


def synthetic_runs(n_draws=20, trajectories=("stationary", "ballistic"), rates=(10.0, 30.0, 60.0, 120.0), seed=0):
    """Lognormal paired errors per (trajectory, rate, K) plus SINS runs; string columns as categories."""
    rng = np.random.default_rng(seed)
    parts = []
    draws = np.arange(n_draws)
    for traj in trajectories:
        effect = rng.normal(0, 0.6, n_draws)
        for w1 in rates:
            for k, mu in LOG_MEDIANS.items():
                parts.append(_rows(traj, "srm" if k == 0 else "crm", k, w1, draws,
                                   np.exp(mu + effect + rng.normal(0, 0.2, n_draws))))
        parts.append(_rows(traj, "sins", float("nan"), 0.0, draws, np.exp(6.0 + effect)))
    df = pd.concat(parts, ignore_index=True)
    for c in ("study", "trajectory", "scheme", "imu_model", "status"):
        df[c] = pd.Categorical(df[c], categories=sorted(set(df[c]) | ({"diverged"} if c == "status" else set())))
    return df


def _rows(traj, scheme, k, w1, draws, value):
    return pd.DataFrame({
        "study": "synthetic", "trajectory": traj, "scheme": scheme, "K": float(k), "omega_r1_dps": w1,
        "omega_r2_dps": 0.0 if np.isnan(k) else k * w1, "imu_model": "bias_only", "draw": draws, "seed": 1,
        "run_id": [f"{traj}/{scheme}/{k:g}/{w1:g}/{d}" for d in draws], "duration_s": 60.0, "status": "ok",
        "ph_final_m": value, "pU_final_m": -0.2 * value, "roll_maxabs_deg": -0.01 * value,
        "pitch_maxabs_deg": 0.01 * value, "yaw_maxabs_deg": 0.02 * value, "v3_final_mps": 0.05 * value,
    })


def synthetic_timeseries(runs, n_t=41, duration=60.0, seed=0):
    """float32 error series that grow like t (velocity) and t^2 (position); SINS > SRM > CRM."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, duration, n_t).astype(np.float32)
    size = {"sins": 100.0, "srm": 10.0, "crm": 0.5}
    frames = []
    for rid, scheme in zip(runs["run_id"].astype(str), runs["scheme"].astype(str)):
        a = size[scheme] * rng.lognormal(0, 0.3)
        cols = {c: (1e-3 * a * np.sin(t) * t / duration).astype(np.float32) for c in TS_COLUMNS}
        cols["dv_3"] = (0.01 * a * t / duration).astype(np.float32)
        cols["dp_h"] = (a * (t / duration) ** 2).astype(np.float32)
        frames.append(pd.DataFrame({"run_id": rid, "t": t, **cols}))
    return pd.concat(frames, ignore_index=True)


@pytest.fixture(scope="module")
def runs():
    df = synthetic_runs()
    df.loc[df.index[(df["K"] == 1.0) & (df["draw"] == 0)], "status"] = "diverged"
    return df


@pytest.fixture(scope="module")
def boot(runs):
    return stats.bootstrap_medians(runs, "horizontal_position_final", n_resamples=2000, seed=3)


def _check_units(fig):
    """Every visible axes: x and y labels with a '(unit)'; colour bars: their label has a unit."""
    checked = 0
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        if hasattr(ax, "_colorbar"):
            assert UNIT.search(ax.get_ylabel()), ax.get_ylabel()
            continue
        assert UNIT.search(ax.get_xlabel()), ax.get_xlabel()
        assert UNIT.search(ax.get_ylabel()), ax.get_ylabel()
        checked += 1
    assert checked >= 1


def _render(build):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig = build()
        fig.canvas.draw()
    _check_units(fig)
    return fig


def test_use_log_scale_rule():
    assert plots.use_log_scale([1.0, 31.0])
    assert not plots.use_log_scale([1.0, 29.0])
    assert not plots.use_log_scale([0.0, 100.0])   # zero or negative values: linear
    assert not plots.use_log_scale([-1.0, 100.0])
    assert not plots.use_log_scale([5.0])


def test_error_distribution(runs):
    fig = _render(lambda: plots.plot_error_distribution(runs, "horizontal_position_final", "bias_only", 60.0))
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title().split(" ")[0] for ax in panels] == ["ballistic", "stationary"]
    assert all(ax.get_yscale() == "log" for ax in panels)  # SRM and SINS are decades above CRM
    assert all("1 diverged run excluded" in ax.get_title() for ax in panels)
    labels = [t.get_text() for t in panels[0].get_xticklabels()]
    assert labels[1] == "0\n(SRM)" and len(labels) == len(LOG_MEDIANS)
    plots.close(fig)
    # a narrow spread stays linear
    narrow = runs[runs["K"].isin([2.0, 3.0, 4.0])]
    fig = _render(lambda: plots.plot_error_distribution(narrow, "velocity_final", omega_r1_dps=60.0,
                                                        show_sins=False))
    assert all(ax.get_yscale() == "linear" for ax in fig.axes if ax.get_visible())
    plots.close(fig)


def test_median_heatmap(runs):
    fig = _render(lambda: plots.plot_median_heatmap(runs))
    grid = plots.median_grid(runs, "horizontal_position_final", "bias_only", "stationary")
    assert grid.shape == (4, len(LOG_MEDIANS))
    assert list(grid.columns) == sorted(LOG_MEDIANS)
    plots.close(fig)


def test_rate_dependence(runs):
    fig = _render(lambda: plots.plot_rate_dependence(runs, "horizontal_position_final", K=2.0))
    ax = fig.axes[0]
    assert ax.get_xlabel() == plots.RATE_AXIS_LABEL
    assert len(ax.get_lines()) >= 3  # two trajectories and the 20 deg/s marker
    plots.close(fig)


def test_error_envelopes(runs):
    sub = runs[runs["draw"] < 6]
    ts = synthetic_timeseries(sub)
    fig = _render(lambda: plots.plot_error_envelopes(runs, ts, "stationary", omega_r1_dps=60.0, K=2.0))
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert len(axes) == 3
    assert axes[1].get_yscale() == "log" and axes[2].get_yscale() == "log"  # SINS/CRM span decades
    assert axes[0].get_yscale() == "linear"  # signed roll error
    legend = [t.get_text() for t in axes[0].get_legend().get_texts()]
    assert legend == ["SINS (n = 6)", "SRM (n = 6)", "CRM K = 2 (n = 6)"]
    env = plots.envelopes(sub[(sub["scheme"].astype(str) == "sins") & (sub["trajectory"].astype(str) == "stationary")],
                          ts, "dp_h")
    assert len(env) == 41 and (env["low"] <= env["median"]).all() and (env["median"] <= env["high"]).all()
    plots.close(fig)
    with pytest.raises(ValueError, match="several rates"):
        plots.plot_error_envelopes(runs, ts, "stationary", K=2.0)


def test_best_k_probability(boot):
    fig = _render(lambda: plots.plot_best_k_probability(boot, omega_r1_dps=60.0))
    assert len([ax for ax in fig.axes if ax.get_visible()]) == 2
    plots.close(fig)


def test_theory_vs_simulation():
    cmp = pd.DataFrame({"trajectory": "stationary", "omega_r1_dps": 60.0, "imu_model": "bias_only",
                        "measure": "horizontal_position_final", "unit": "m", "K": [0.0, 2.0, 3.0, 4.0],
                        "predicted": [50.0, 1.3, 0.8, 0.6], "simulated": [40.0, 1.9, 1.0, 0.9],
                        "ci_low": [30.0, 1.5, 0.8, 0.7], "ci_high": [55.0, 2.4, 1.3, 1.2],
                        "spearman_rho": 1.0, "spearman_p": 0.0, "n_K": 4})
    fig = _render(lambda: plots.plot_theory_vs_simulation(cmp))
    ax = fig.axes[0]
    assert ax.get_yscale() == "log" and "ρ = 1.00" in ax.get_title()
    plots.close(fig)


def test_save_figure_png_pdf_reproducible(tmp_path, runs):
    warnings.simplefilter("error")  # pytest restores the filters after the test
    fig = plots.plot_error_distribution(runs, omega_r1_dps=60.0)
    png, pdf = plots.save_figure(fig, tmp_path / "fig" / "distribution")
    assert png.name == "distribution.png" and pdf.name == "distribution.pdf"
    first = (png.read_bytes(), pdf.read_bytes())
    assert first[0][:8] == b"\x89PNG\r\n\x1a\n" and first[1][:5] == b"%PDF-"
    plots.save_figure(fig, tmp_path / "fig" / "distribution")
    assert (png.read_bytes(), pdf.read_bytes()) == first
    # a freshly built figure of the same data gives the same bytes too (jitter is seeded)
    again = plots.plot_error_distribution(runs, omega_r1_dps=60.0)
    png2, pdf2 = plots.save_figure(again, tmp_path / "distribution_again")
    assert png2.read_bytes() == first[0] and pdf2.read_bytes() == first[1]
    assert plots.figure_svg(fig) == plots.figure_svg(fig)
    assert not list((tmp_path / "fig").glob(".*"))  # no temporary files left
    plots.close(fig)
    plots.close(again)
