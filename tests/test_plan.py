
import numpy as np
import pandas as pd
import pytest

from crmsim import config, plan
from crmsim.errors import ConfigError

BASE = {
    "seed": 3,
    "imu_models": {"a": {"spec": "bias_only", "distribution": "normal"}, "b": {"spec": "paper_table1"}},
    "studies": {"s": {"trajectories": ["stationary", "ballistic"], "duration_s": {"stationary": 10},
                      "imu_models": ["a", "b"], "draws": 3,
                      "schemes": [{"scheme": "sins"}, {"scheme": "srm", "omega_r1_dps": [60]},
                                  {"scheme": "crm", "omega_r1_dps": [30, 60], "k": [0, "1/2", 2, -3]},
                                  {"scheme": "crm", "pairs_dps": [[60, 120], [45, 180]]}]}},
}


def test_expand_counts_and_dedup():
    cfg = config.validate_config(BASE)
    p = plan.expand_config(cfg)
    # settings per trajectory: sins, srm60, crm: {30,60}x{0,1/2,2,-3} (K=0 at 60 is the same srm60), pairs 2
    per_traj = 1 + 1 + (2 * 4 - 1) + 1      # (60,120) duplicates K=2 at 60
    assert len(p) == 2 * per_traj * 2 * 3
    assert p.run_id.is_unique
    assert set(p.scheme) == {"sins", "srm", "crm"}
    assert p.loc[p.scheme == "srm", "K"].eq(0).all() and p.loc[p.scheme == "sins", "K"].isna().all()
    crm = p[p.scheme == "crm"]
    np.testing.assert_allclose(crm.omega_r2_dps, crm.K * crm.omega_r1_dps)


def test_run_id_is_deterministic_and_content_addressed():
    cfg = config.validate_config(BASE)
    a = plan.expand_config(cfg)
    b = plan.expand_config(cfg).sample(frac=1, random_state=1)
    assert set(a.run_id) == set(b.run_id)
    changed = dict(BASE, imu_models={"a": {"spec": "bias_only", "distribution": "fixed"}, "b": {"spec": "paper_table1"}})
    c = plan.expand_config(config.validate_config(changed))
    ids_a = set(a[a.imu_model == "a"].run_id)
    ids_c = set(c[c.imu_model == "a"].run_id)
    assert not ids_a & ids_c                                    # the model's content changed
    assert set(a[a.imu_model == "b"].run_id) == set(c[c.imu_model == "b"].run_id)


def test_chunks_respect_budget_and_are_reproducible():
    cfg = config.validate_config(BASE)
    p = plan.expand_config(cfg)
    c1 = plan.assign_chunks(p, 5e5)
    c2 = plan.assign_chunks(p.sample(frac=1, random_state=5), 5e5)
    pd.testing.assert_frame_equal(c1, c2)
    n = plan.estimated_samples(c1)
    for _, g in c1.assign(n=n).groupby("chunk"):
        # within budget, or a single draw that alone exceeds it
        assert g.n.sum() <= 5e5 or g.draw.nunique() == 1
        assert g.trajectory.nunique() == 1 and g.imu_model.nunique() == 1 and g.omega_r1_dps.nunique() == 1
    assert all(c.startswith("trajectory~") and "/block~" in c and "=" not in c for c in c1.chunk)


def test_growing_draws_keeps_existing_chunks():
    import copy
    small = config.validate_config(copy.deepcopy(BASE))
    big_raw = copy.deepcopy(BASE)
    big_raw["studies"]["s"]["draws"] = 7
    big = config.validate_config(big_raw)
    a = plan.assign_chunks(plan.expand_config(small), 2.5e5)
    b = plan.assign_chunks(plan.expand_config(big), 2.5e5)
    old = b[b.run_id.isin(a.run_id)].set_index("run_id").chunk
    assert (a.set_index("run_id").chunk.loc[old.index] == old).all()
    # every chunk that holds only old draws has exactly the same runs as before
    full_old = [c for c, g in b.groupby("chunk") if g.run_id.isin(a.run_id).all()]
    for c in full_old:
        assert set(b[b.chunk == c].run_id) == set(a[a.chunk == c].run_id)
    assert full_old


@pytest.mark.parametrize("mutate,field", [
    (lambda c: c["studies"]["s"].update(draws=-1), "studies.s.draws"),
    (lambda c: c["studies"]["s"].update(trajectories=[]), "studies.s.trajectories"),
    (lambda c: c["studies"]["s"].update(drawz=3), "studies.s.drawz"),
    (lambda c: c["studies"]["s"]["schemes"].append({"scheme": "crm", "omega_r1_dps": [60], "k": []}), "k"),
    (lambda c: c["studies"]["s"]["schemes"].append({"scheme": "crm", "omega_r1_dps": [60], "k": ["x/y"]}), "k"),
    (lambda c: c.update(earth="flat"), "earth"),
    (lambda c: c["studies"]["s"].update(imu_models=["zzz"]), "studies.s.imu_models"),
])
def test_bad_config_names_the_key(mutate, field):
    import copy
    cfg = copy.deepcopy(BASE)
    mutate(cfg)
    with pytest.raises(ConfigError) as ei:
        config.validate_config(cfg)
        plan.expand_config(cfg)
    assert field in ei.value.field


def _reference_order(frame):
    """The canonical order by a plain stable sort (what sort_plan did before it looked for sorted input)."""
    key = frame.assign(_dur=frame.duration_s.fillna(-1.0))
    return frame.loc[key.sort_values(plan.PLAN_ORDER, kind="mergesort").index].reset_index(drop=True)


def test_sort_plan_equals_a_full_stable_sort_on_sorted_shuffled_and_tied_rows():
    cfg = config.load_config("config/test.yaml")
    table = pd.concat([plan.expand_study(cfg, s) for s in cfg["studies"]], ignore_index=True)
    rng = np.random.default_rng(3)
    canonical = _reference_order(table)
    swapped = canonical.copy()
    swapped.iloc[[5, 6]] = swapped.iloc[[6, 5]].to_numpy()            # one adjacent pair out of order
    tied = canonical.copy()
    tied["run_id"] = "same"                                            # ties on every key: kept in place
    settings = canonical.groupby(["study", "trajectory", "scheme", "omega_r1_dps", "omega_r2_dps"], sort=False)
    blocks_reversed = pd.concat([rows for _, rows in settings][::-1], ignore_index=True)
    cases = {"sorted": canonical, "blocks reversed": blocks_reversed, "as expanded": table,
             "shuffled": table.sample(frac=1.0, random_state=rng.integers(1 << 31)), "one swap": swapped, "tied": tied.iloc[::-1], "categories": canonical.astype({"scheme": "category"}),
             "reversed categories": canonical.astype({"scheme": pd.CategoricalDtype(
                 sorted(canonical.scheme.unique(), reverse=True))}),
             "a missing draw": canonical.astype({"draw": float}).assign(draw=lambda f: f.draw.where(f.index != 3)),
             "Python strings": canonical.astype({"trajectory": object, "run_id": object}),
             "Python strings, swapped": swapped.astype({"trajectory": object, "run_id": object})}
    for name, frame in cases.items():
        pd.testing.assert_frame_equal(plan.sort_plan(frame), _reference_order(frame), obj=name)
    # the blocks' own order is what is found without a full sort; rows out of order inside a block are not
    blocks = plan._order_of_blocks(table.assign(_dur=table.duration_s.fillna(-1.0)))
    assert blocks is not None and not np.array_equal(blocks, np.arange(len(table)))
    assert plan._order_of_blocks(swapped.assign(_dur=swapped.duration_s.fillna(-1.0))) is None
