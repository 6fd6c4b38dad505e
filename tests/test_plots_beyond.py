"""Figures of the beyond-the-paper studies render without warnings, in grayscale-safe form."""
import warnings

import numpy as np
import pandas as pd
import pytest

from crmsim import plots


def _budget_frame():
    rows = []
    for K in (2.0, 3.0):
        for ch in ("horizontal", "vertical", "roll", "yaw"):
            for t, sh in (("bias", 0.2), ("scale_factor", 0.5), ("installation", 0.25), ("noise", 0.05)):
                rows.append(dict(trajectory="stationary", omega_r1_dps=60.0, K=K, channel=ch, term=t,
                                 method="one_at_a_time", share=sh))
            rows.append(dict(trajectory="stationary", omega_r1_dps=60.0, K=K, channel=ch, term="total",
                             method="one_at_a_time", share=1.0))
    return pd.DataFrame(rows)


def test_error_budget_figure(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig = plots.plot_error_budget(_budget_frame(), "stationary")
        files = plots.save_figure(fig, tmp_path / "budget")
    assert {f.suffix for f in files} == {".png", ".pdf"}
    ax = fig.axes[0]
    assert "share" in ax.get_ylabel() and "K" in ax.get_xlabel()
    # stacked to the total
    tops = [p.get_y() + p.get_height() for p in ax.patches]
    assert max(tops) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="no regression rows"):
        plots.plot_error_budget(_budget_frame(), "stationary", method="regression")


def test_scheme_comparison_figure():
    rng = np.random.default_rng(0)
    rows = []
    for sch, scale in (("crm", 1.0), ("crm_reversing", 0.1)):
        for w in (20.0, 60.0, 100.0):
            for d in range(10):
                rows.append(dict(trajectory="stationary", imu_model="sf_only", scheme=sch, K=2.0, omega_r1_dps=w,
                                 draw=d, status="ok", roll_maxabs_deg=scale * w * 1e-3 * (1 + 0.1 * rng.normal())))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig = plots.plot_scheme_comparison(pd.DataFrame(rows), "roll_max_abs")
    ax = fig.axes[0]
    assert ax.get_xlabel().startswith("ω_r1") and "deg" in ax.get_ylabel()
    assert len(ax.get_legend().get_texts()) == 2
