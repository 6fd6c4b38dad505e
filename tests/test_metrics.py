"""crmsim.metrics: the vectorised statistics columns agree with the per-run form and the schema order."""
import numpy as np

from crmsim import metrics, units


def test_stats_columns_match_per_run_dicts_and_column_order():
    rng = np.random.default_rng(3)
    stats = rng.normal(size=(5, len(metrics.QUANTITIES), len(metrics.STATS)))
    cols = metrics.stats_columns(stats)
    assert list(cols) == metrics.stat_columns()
    for d in range(5):
        one = metrics.stats_to_dict(stats[d])
        assert list(one) == list(cols)
        assert all(one[c] == cols[c][d] for c in cols)
    # units at the boundary: the Euler errors in degrees, the rest in SI
    i_roll = [q for q, _, _ in metrics.QUANTITIES].index("roll")
    assert np.allclose(cols["roll_rms_deg"], stats[:, i_roll, metrics.STATS.index("rms")] / units.DEG)
    i_pn = [q for q, _, _ in metrics.QUANTITIES].index("pN")
    assert np.array_equal(cols["pN_final_m"], stats[:, i_pn, 0])
