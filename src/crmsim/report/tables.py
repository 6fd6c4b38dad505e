"""The report's tables as rows for the template: the verdict table and matrix, Table 7 beside the
paper's values, and Table 7 per IMU error model."""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np
import pandas as pd

from .. import stats
from ..table7 import PAPER_TABLE7, TABLE7_SCHEMES
from .. import table7 as _table7
from .formatting import MEASURE_SHORT, _short, num, p_text


def _fmt_cell(x) -> str:
    """A value as data-attribute text: '' for NaN, floats exactly (17 significant digits), else str."""
    if isinstance(x, (float, np.floating)):
        return "" if not math.isfinite(float(x)) else format(float(x), ".17g")
    return str(x)


def verdict_rows(verdicts: pd.DataFrame) -> list[dict]:
    """Rows of the HTML verdict table: raw values (data attributes) and display texts."""
    rows = []
    for r in verdicts.to_dict("records"):
        scope = [str(r["study"]), str(r["trajectory"])]
        if math.isfinite(float(r["omega_r1_dps"])):
            scope.append(f"ω_r1 = {_short(r['omega_r1_dps'])} deg/s")
        scope.append(str(r["imu_model"]))
        if math.isfinite(float(r["K"])):
            scope.append(f"K = {_short(r['K'])}")
        if r["claim"] == "rate_above_20dps_hardly_matters":
            best = f"lowest median {num(r['best_median'])} {r['unit']}" if math.isfinite(
                float(r["best_median"])) else ""
        else:
            best = (f"K = {_short(r['best_K'])}: {num(r['best_median'])} {r['unit']}"
                    if math.isfinite(float(r["best_K"])) else "")
        rows.append({
            "data": {c: _fmt_cell(r[c]) for c in ("study", "comparison", "trajectory", "omega_r1_dps", "imu_model",
                                                  "K", "measure", "claim", "verdict")},
            "scope": " · ".join(scope), "comparison": r["comparison"],
            "measure": stats.PRIMARY_MEASURES[r["measure"]].description if r["measure"] in stats.PRIMARY_MEASURES
            else str(r["measure"]),
            "claim_text": r["claim_text"], "verdict": r["verdict"], "best": best,
            "friedman_p": p_text(r["friedman_p"]), "reason": r["reason"],
        })
    return rows


def verdict_matrix(verdicts: pd.DataFrame) -> list[dict]:
    """The verdicts as one compact table per claim: rows = groups (study, trajectory, omega_r1, IMU model, K),
    columns = measures, cells = verdict and the best K (K claims) or the Friedman p (rate claim).

    Every verdict row appears in exactly one cell.  Returns [{'claim', 'claim_text',
    'measures': [(name, heading)], 'rows': [{'scope', 'cells': {measure: cell}}]}].
    """
    out = []
    rows = verdict_rows(verdicts)
    records = verdicts.to_dict("records")
    for claim, text in stats.CLAIMS.items():
        idx = [i for i, r in enumerate(records) if r["claim"] == claim]
        if not idx:
            continue
        measures = [m for m in stats.PRIMARY_MEASURES if any(records[i]["measure"] == m for i in idx)]
        measures += sorted({records[i]["measure"] for i in idx} - set(measures))
        groups: dict[tuple, dict] = {}
        for i in idx:
            r, shown = records[i], rows[i]
            key = tuple(shown["data"][c] for c in ("study", "comparison", "trajectory", "omega_r1_dps", "imu_model", "K"))
            g = groups.setdefault(key, {"scope": shown["scope"], "cells": {}})
            if claim == "rate_above_20dps_hardly_matters":
                detail = f"Friedman p {p_text(r['friedman_p'])}"
            else:
                detail = f"best K = {_short(r['best_K'])}" if math.isfinite(float(r["best_K"])) else ""
            g["cells"][r["measure"]] = {"verdict": r["verdict"], "detail": detail, "data": shown["data"]}
        out.append({"claim": claim, "claim_text": text,
                    "measures": [(m, MEASURE_SHORT.get(m, m)) for m in measures], "rows": list(groups.values())})
    return out


def table7_rows(table7: pd.DataFrame) -> list[dict]:
    """Rows of the side-by-side Table 7 (paper SRM/CRM against our medians and 5–95 % ranges)."""
    out = []
    if table7.empty:
        return out
    for q, (label, unit, col, _, _) in PAPER_TABLE7.items():
        g = table7.loc[table7["quantity"] == q]
        row = {"quantity": q, "label": label, "unit": unit, "cells": {}}
        for scheme_label in TABLE7_SCHEMES:
            s = g.loc[g["scheme_label"] == scheme_label]
            if s.empty:
                continue
            s = s.iloc[0]
            row["cells"][scheme_label] = {
                "paper": f"{float(s['paper']):g}" if math.isfinite(float(s["paper"])) else "—",
                "median": num(s["median"]), "range": f"{num(s['p05'])} to {num(s['p95'])}",
                "median_abs": num(s["median_abs"]), "n_ok": int(s["n_ok"]),
            }
        out.append(row)
    return out


def table7_ratios(table7: pd.DataFrame) -> list[dict]:
    """|SRM| / |CRM 60/120| per Table 7 quantity: the paper's and ours (ratio of the medians of |maximum|)."""
    out = []
    if table7.empty:
        return out
    for q, (label, unit, *_rest) in PAPER_TABLE7.items():
        g = table7.loc[table7["quantity"] == q].set_index("scheme_label")
        if not {"SRM", "CRM 60/120"} <= set(g.index):
            continue
        srm, crm = g.loc["SRM"], g.loc["CRM 60/120"]
        paper = abs(float(srm["paper"])) / abs(float(crm["paper"])) if float(crm["paper"]) != 0 else float("nan")
        ours = float(srm["median_abs"]) / float(crm["median_abs"]) if float(crm["median_abs"]) > 0 else float("nan")
        out.append({"quantity": q, "label": label, "paper": num(paper, 2), "ours": num(ours, 2)})
    return out


def listed_imu_model(config: Mapping) -> str | None:
    """The config's model of the IMU the paper lists: Table 1, every term, constants drawn."""
    for name, m in (config.get("imu_models") or {}).items():
        if m.get("spec") == "paper_table1" and not m.get("terms") and m.get("distribution") == "normal":
            return name
    return None


def table7_model_view(t7m: pd.DataFrame, config: Mapping) -> dict:
    """Template data of the Table 7 error-model comparison: one column per IMU model, nine rows of three lines
    (SRM, CRM, gain |SRM|/|CRM| with its 95 % interval), the distances and the finding."""
    if t7m.empty:
        return {"models": [], "rows": [], "distances": [], "finding": ""}
    models = list(dict.fromkeys(t7m["imu_model"].astype(str)))
    rows = []
    for q, (label, unit, *_rest) in PAPER_TABLE7.items():
        g = t7m.loc[t7m["quantity"] == q].set_index(t7m.loc[t7m["quantity"] == q, "imu_model"].astype(str))
        if g.empty:
            continue
        first = g.iloc[0]

        def gain(r):
            if not math.isfinite(float(r["gain"])):
                return "—"
            ci = "" if r["gain_low"] == r["gain_high"] else f" [{num(r['gain_low'], 2)}, {num(r['gain_high'], 2)}]"
            return f"{num(r['gain'], 2)}{ci}"
        rows.append({"quantity": q, "label": label, "unit": unit, "lines": [
            {"what": "SRM", "paper": f"{first['paper_srm']:g}", "cells": [num(g.loc[m, "srm"]) for m in models]},
            {"what": "CRM 60/120", "paper": f"{first['paper_crm']:g}", "cells": [num(g.loc[m, "crm"]) for m in models]},
            {"what": "|SRM| / |CRM|", "paper": num(first["paper_gain"], 2), "cells": [gain(g.loc[m]) for m in models]},
        ]})
    dist = _table7.model_distances(t7m)
    return {"models": models, "rows": rows,
            "distances": [{"imu_model": r.imu_model, "distance": num(r.distance, 2), "srm": num(r.distance_srm, 2),
                           "crm": num(r.distance_crm, 2), "n_draws": int(r.n_draws)} for r in dist.itertuples()],
            "finding": _table7.finding(t7m, listed_imu_model(config))}
