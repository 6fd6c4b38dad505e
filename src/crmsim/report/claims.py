"""Plain-language answers to the paper's claims, from the verdict table: the verdict counts per group
and the sentences of the report's first section."""
from __future__ import annotations

import math
from typing import Mapping

import pandas as pd

from .. import stats
from .formatting import MEASURE_SHORT, _short, k_text
from .roles import MAIN_MEASURE, _CLAIM_ORDER, _COMPARISON_ORDER, _is, _str_col


VERDICT_LEVELS = ("yes", "no", "equivalent", "undecided", "n/a")
_VERDICT_WORDS = {lv: lv for lv in VERDICT_LEVELS}


def verdict_counts(verdicts: pd.DataFrame) -> pd.DataFrame:
    """Counts of each verdict (VERDICT_LEVELS) per (claim, comparison, IMU model), in report order."""
    rows = []
    if verdicts.empty:
        return pd.DataFrame(columns=["claim", "claim_text", "comparison", "imu_model", *VERDICT_LEVELS, "total"])
    v = verdicts.assign(imu_model=_str_col(verdicts["imu_model"]))
    for (claim, comp, model), g in v.groupby(["claim", "comparison", "imu_model"], sort=False):
        counts = g["verdict"].astype(str).value_counts()
        rows.append({"claim": claim, "claim_text": g["claim_text"].iloc[0], "comparison": comp, "imu_model": model,
                     **{lv: int(counts.get(lv, 0)) for lv in VERDICT_LEVELS}, "total": int(len(g))})
    out = pd.DataFrame(rows)
    out["_c"] = out["claim"].map(_CLAIM_ORDER)
    out["_p"] = out["comparison"].map(_COMPARISON_ORDER)
    return out.sort_values(["_c", "_p", "imu_model"], kind="mergesort").drop(columns=["_c", "_p"]).reset_index(
        drop=True)


def _count_phrase(counts: Mapping[str, int], total: int) -> str:
    bits = [f"{_VERDICT_WORDS[lv]} in {counts[lv]}" for lv in VERDICT_LEVELS if counts.get(lv)]
    return ", ".join(bits) + f" of {total}"


_SUMMARY = {
    "k2_or_k3_best": ("Of {n} groups, the best K (smallest mean) is 2 or 3 in {yes} and is not in {no}; in "
                      "{equivalent} K = 2 or 3 and another K are within the margin of each other; {undecided} "
                      "remain undecided."),
    "k_in_pm1_worse": ("Of {n} groups, every tested K in [−1, 1] is worse than the best K outside it in {yes}; in "
                       "{no} the best K lies in [−1, 1]; in {equivalent} the best inside and outside are within the "
                       "margin; {undecided} remain undecided."),
    "rate_above_20dps_hardly_matters": ("Of {n} groups, the means at every rate ≥ 20 deg/s are within the margin "
                                        "of each other in {yes}, differ by more than it in {no}; {undecided} "
                                        "remain undecided."),
}


def _answer(verdicts: pd.Series) -> str:
    """Overall word for a claim from its group verdicts (n/a ignored).

    A verdict level when every judged group has it; 'mostly <level>' when more than
    half do; 'depends on the group' otherwise (each group's own verdict is decided:
    the claim holds for some settings and not for others); 'not judged' without any
    judged group.
    """
    judged = verdicts[verdicts != "n/a"]
    if judged.empty:
        return "not judged"
    for level in VERDICT_LEVELS[:-1]:
        if (judged == level).all():
            return level
    for level in VERDICT_LEVELS[:-1]:
        if float((judged == level).mean()) > 0.5:
            return f"mostly {level}"
    return "depends on the group"


def answer_class(answer: str) -> str:
    """CSS class of an answer word ('v-yes', 'v-no', 'v-equivalent', 'v-undecided', 'v-na')."""
    word = answer.split()[-1]
    return {"yes": "v-yes", "no": "v-no", "equivalent": "v-equivalent", "undecided": "v-undecided",
            "group": "v-mixed"}.get(word, "v-na")


def claim_statements(verdicts: pd.DataFrame, measure: str = MAIN_MEASURE) -> list[dict]:
    """Plain-language answers per claim, computed from the verdicts.

    Returns [{'claim', 'claim_text', 'answer', 'answer_class', 'summary', 'sentences'}]:
    'answer' is the overall word on the main measure over the judged groups
    (:func:`_answer`); 'summary' counts the verdicts and says how sure they are; 'sentences' give the
    counts and the best K per comparison and IMU model, and the measures where the
    answer was 'no'.
    """
    out = []
    if verdicts.empty:
        return out
    desc = stats.PRIMARY_MEASURES[measure].description if measure in stats.PRIMARY_MEASURES else measure
    for claim, text in stats.CLAIMS.items():
        v = verdicts.loc[verdicts["claim"] == claim]
        if v.empty:
            continue
        main = v.loc[_is(v["measure"], measure)]
        verdict = main["verdict"].astype(str)
        judged = verdict[verdict != "n/a"]
        counts = {lv: int((judged == lv).sum()) for lv in VERDICT_LEVELS}
        summary = (_SUMMARY[claim].format(n=len(judged), **counts) if len(judged)
                   else "No group could be judged on this measure.")
        if len(judged):
            alphas = main.loc[verdict != "n/a", "alpha"].astype(float).dropna()
            specs = sorted(set(main.loc[verdict != "n/a", "delta_spec"].astype(str)) - {""})
            procs = sorted(set(main.loc[verdict != "n/a", "procedure"].astype(str)) - {""})
            if len(alphas):
                summary += (f" Each decided verdict holds with probability ≥ {100 * (1 - alphas.max()):g} % "
                            f"({'; '.join(procs)}; margin δ: {'; '.join(specs)}).")
            need = pd.to_numeric(main.loc[verdict == "undecided", "draws_needed"], errors="coerce").dropna()
            if len(need):
                summary += f" The undecided groups would need up to {int(need.max())} draws each to be decided."
        if int((verdict == "n/a").sum()):
            summary += f" {int((verdict == 'n/a').sum())} group(s) could not be judged (n/a)."
        sentences = []
        for (comp, model), g in main.groupby([main["comparison"], _str_col(main["imu_model"])], sort=False):
            reasons = g["reason"].astype(str)
            if len(g) and reasons.str.startswith("noise arm").all():
                sentences.append(f"{comp}, {model}: " + "; ".join(
                    f"{r.trajectory}: {r.reason.split(': ', 1)[1].split('; ')[0]}" for r in g.itertuples()))
                continue
            gc = g["verdict"].astype(str).value_counts()
            s = f"{comp}, {model}: {_count_phrase(gc, len(g))} groups"
            if claim != "rate_above_20dps_hardly_matters":
                best = g.loc[g["verdict"] != "n/a", "best_K"].dropna().astype(float)
                if len(best):
                    freq = best.value_counts()
                    s += "; best K: " + ", ".join(f"{k_text(k)} ({n}×)" for k, n in freq.items())
            else:
                s += "; " + ", ".join(f"K = {_short(r.K)} on {r.trajectory}: {r.verdict}" for r in g.itertuples()
                                      if math.isfinite(float(r.K)))
            sentences.append(s)
        all_counts = v["verdict"].astype(str).value_counts()
        tail = f"All {len(v)} tests (every measure): {_count_phrase(all_counts, len(v))}"
        no = v.loc[v["verdict"] == "no"]
        if len(no):
            per = no["measure"].astype(str).value_counts()
            tail += "; 'no' for " + ", ".join(f"{MEASURE_SHORT.get(m, m)} ({n})" for m, n in per.items())
        sentences.append(tail + ".")
        answer = _answer(verdict)
        out.append({"claim": claim, "claim_text": text, "answer": answer, "answer_class": answer_class(answer),
                    "summary": summary,
                    "measure": desc, "sentences": sentences})
    return out
