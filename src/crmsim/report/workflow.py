"""Workflow wiring: the file names and rule parameters of the analysis rules
(workflow/rules/analysis.smk), built once from the config and the studies' plans."""
from __future__ import annotations

import json
from typing import Mapping

import pandas as pd

from .. import stats
from .figures import FIGURES, figure_plan, figure_stems, report_caption_file
from .roles import K_STUDY, PAPER_STUDY, RATE_STUDY, STATS_TABLES, TABLE7_STUDY, _str_col


def canonical_json(value) -> str:
    """JSON text with sorted keys (rule params that do not depend on YAML key order)."""
    return json.dumps(value, sort_keys=True)


class AnalysisFiles:
    """File names and rule parameters of the analysis rules (workflow/rules/analysis.smk).

    Built once when the DAG is built from the validated config, the studies' plans
    (study -> run table) and the report folder.  Methods that take ``wildcards``
    are the rules' named input/params functions; every params value is canonical
    JSON, so YAML key order never triggers a rerun, and each rule gets only what it
    uses.
    """

    def __init__(self, config: Mapping, plans: Mapping[str, pd.DataFrame], report_dir: str, *,
                 stats_dir: str = "results/stats", n_resamples: int = stats.MIN_RESAMPLES,
                 alpha: float = stats.ALPHA, min_rate_dps: float = 20.0):
        self.config = config
        self.plans = plans
        self.report_dir = str(report_dir)
        self.stats_dir = str(stats_dir)
        self.n_resamples = int(n_resamples)
        self.alpha = float(alpha)
        self.min_rate_dps = float(min_rate_dps)
        #: the studies that answer the report's questions, in role order
        self.studies = [s for s in (K_STUDY, RATE_STUDY, PAPER_STUDY, TABLE7_STUDY) if s in plans]
        #: the figures (they depend on the plans only)
        self.figures = figure_plan({s: plans[s] for s in self.studies})

    # ---------------------------------------------------------------- files
    def stats_file(self, name: str) -> str:
        return f"{self.stats_dir}/{name}.parquet"

    def stats_outputs(self) -> dict:
        return {n: self.stats_file(n) for n in STATS_TABLES}

    def figure_files(self, kind: str | None, ext: str) -> list[str]:
        """Figure files of one kind (all kinds when kind is None) under the report folder."""
        return [f"{self.report_dir}/figures/{stem}.{ext}" for stem in figure_stems(self.figures, kind)]

    def figure_outputs(self, report, caption_dir: str = ".snakemake/crmsim/figure_captions") -> dict:
        """The figures rule's PNG outputs, one named output per kind of :data:`crmsim.report.figures.FIGURES`
        marked for Snakemake's ``--report``: ``report`` is Snakemake's ``report()`` (the Snakefile passes it,
        so the package does not import Snakemake); each kind's caption text is written to
        ``<caption_dir>/<kind>.rst`` (under the working directory), the file ``report()`` wants."""
        return {k.name: report(self.figure_files(k.name, "png"), caption=report_caption_file(k.name, caption_dir),
                               category=k.category, subcategory=k.subcategory) for k in FIGURES.values()}

    def report_files(self) -> dict:
        return {"html": f"{self.report_dir}/report.html", "pdf": f"{self.report_dir}/report.pdf"}

    def _runs(self, prefix: str = "") -> dict:
        return {f"{prefix}{s}": f"results/{s}/runs.parquet" for s in self.studies}

    # ---------------------------------------------------------------- input functions
    def stats_inputs(self, wildcards) -> dict:
        return self._runs()

    def figures_inputs(self, wildcards) -> dict:
        files = {**self._runs("runs_"), "bootstrap": self.stats_file("bootstrap"),
                 "theory": self.stats_file("theory_vs_simulation")}
        if PAPER_STUDY in self.studies:
            files["timeseries"] = f"results/{PAPER_STUDY}/timeseries.parquet"
        return files

    def report_inputs(self, wildcards) -> dict:
        files = self._runs("runs_")
        files.update({f"stats_{n}": self.stats_file(n) for n in STATS_TABLES})
        files.update({f"figure_{f['stem']}": f"{self.report_dir}/figures/{f['stem']}.png" for f in self.figures})
        return files

    def targets(self, wildcards) -> list[str]:
        """The report files, or nothing when the config has none of the report's studies."""
        return list(self.report_files().values()) if self.studies else []

    # ---------------------------------------------------------------- params functions
    def stats_params(self, wildcards) -> str:
        """What the statistics depend on: IMU models (theory), the paper study's rate pairs, test settings."""
        used = sorted({m for s in self.studies for m in _str_col(self.plans[s]["imu_model"])})
        return canonical_json({
            "config": {"imu_models": {m: self.config["imu_models"][m] for m in used},
                       "studies": {s: self.config["studies"][s] for s in self.studies
                                   if s in (PAPER_STUDY, TABLE7_STUDY)},
                       "verdicts": self.config.get("verdicts") or {},
                       "max_draws": {s: int((self.config["studies"][s].get("sequential") or {}).get(
                                         "max_draws", self.config["studies"][s]["draws"])) for s in self.studies
                                     if "draws" in self.config["studies"][s]},
                       "looks": {s: {"block": int(seq["block"]), "max_draws": int(seq["max_draws"]),
                                     "growth": float(seq.get("growth", 1.0))}
                                 for s in self.studies if (seq := self.config["studies"][s].get("sequential"))}},
            "seed": int(self.config["seed"]), "alpha": self.alpha, "n_resamples": self.n_resamples,
            "min_rate_dps": self.min_rate_dps,
        })

    def figures_params(self, wildcards) -> str:
        return canonical_json({"figures": self.figures, "seed": int(self.config["seed"]),
                               "n_resamples": self.n_resamples})

    def report_params(self, wildcards) -> str:
        keys = ("seed", "rate_hz", "earth", "spin", "error_rate_hz", "timeseries_rate_hz", "divergence_bound_m",
                "imu_models")
        cfg = {k: self.config[k] for k in keys if k in self.config}
        cfg["studies"] = {s: self.config["studies"][s] for s in self.studies}
        return canonical_json({
            "title": self.config.get("report", {}).get("title", "crmsim report"), "config": cfg,
            "figures": self.figures, "n_resamples": self.n_resamples, "alpha": self.alpha,
        })
