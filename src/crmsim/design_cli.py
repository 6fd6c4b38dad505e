"""``crmsim design``: choose the rotation scheme for your own IMU, flights and motors.

The options become a config's ``design`` block (crmsim.candidates), written to ``<out>/design.yaml``:
the same file runs the same search through the workflow (``snakemake --configfile <out>/design.yaml``).
The candidates' draws run in rounds as ``crmsim batch`` runs a sequential study (chunk files under
``<out>/design/``; an interrupted design continues from the chunks it wrote), then crmsim.design_report
writes the ranking, the recommendation and the report into ``<out>``.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from types import SimpleNamespace

from .errors import ConfigError

#: CLI option -> key of the design block (the rest of the block keeps its schema default).
_OPTIONS = ("imu", "distribution", "trajectories", "duration_s", "max_rate_dps", "max_accel_dps2", "encoder_bits",
            "measure", "objective", "delta", "alpha", "budget_runs", "block", "growth", "max_draws", "rates_dps",
            "k", "dwell", "theory_keep", "max_candidates")


def _number_list(field, conv=float):
    def parse(s):
        try:
            return [conv(x) for x in s.split(",") if x.strip()]
        except ValueError:
            raise argparse.ArgumentTypeError(f"{field}: got {s!r}; allowed: comma-separated numbers") from None
    return parse


def add_parser(sub):
    p = sub.add_parser(
        "design", help="choose the rotation scheme for an IMU, flights and motor limits",
        description="Build every rotation scheme within the motor limits (SINS, SRM, CRM over omega_r1 and K, "
                    "reversing schemes), drop those the theory marks infeasible or resonant and those the closed "
                    "forms predict far worse, then run paired Monte Carlo draws in rounds, screening out beaten "
                    "candidates, until the best one (or the set within --delta of it) is selected with "
                    "probability >= 1 - alpha or the run budget is spent. Writes a ranked table (Parquet), the "
                    "recommended scheme as crmsim simulate lines and a study config, and an HTML + PDF report.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--imu", required=True, help="built-in IMU spec (paper_table1, bias_only) or an IMU YAML file")
    p.add_argument("--distribution", default="normal", choices=["normal", "fixed"],
                   help="normal: each constant drawn per axis as N(0, value^2); fixed: as given")
    p.add_argument("--trajectory", dest="trajectories", action="append", required=True,
                   help="a flight (stationary, yaw_manoeuvre, accel_decel, ballistic or a YAML file); repeatable")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="run length of every flight (s); default each flight's own")
    p.add_argument("--max-rate-dps", type=float, required=True, help="fastest rate of either platform (deg/s)")
    p.add_argument("--max-accel-dps2", type=float, required=True, help="motor angular acceleration (deg/s^2)")
    p.add_argument("--encoder-bits", type=int, default=0, help="encoder bits per turn (0: perfect)")
    p.add_argument("--measure", default="ph_final_m", help="per-run statistic to minimise (e.g. ph_final_m, p3_rms_m)")
    p.add_argument("--objective", default="worst", choices=["worst", "mean"],
                   help="combine the flights per draw by the worst one or the mean (both are reported)")
    p.add_argument("--delta", type=float, default=0.5, help="indifference margin in the measure's unit")
    p.add_argument("--alpha", type=float, default=0.05, help="1 - alpha: probability that the selection holds")
    p.add_argument("--budget-runs", type=int, default=100000, help="most runs to spend")
    p.add_argument("--block", type=int, default=50, help="draws of the first round")
    p.add_argument("--growth", type=float, default=2.0, help="round r holds block x growth^r draws")
    p.add_argument("--max-draws", type=int, default=2000, help="most draws of any candidate")
    p.add_argument("--rates-dps", type=_number_list("rates_dps"), default=None, metavar="W,W,...",
                   help="omega_r1 grid (deg/s); default 5..max-rate")
    p.add_argument("--k", type=lambda s: [x for x in s.split(",") if x.strip()], default=None, metavar="K,K,...",
                   help="K grid (numbers or p/q); default -5..5 with fractions")
    p.add_argument("--dwell", type=_number_list("dwell", int), default=None, metavar="N,N,...",
                   help="modulation periods between reversals (default 1,2,4)")
    p.add_argument("--theory-keep", type=float, default=3.0, help="simulate candidates predicted within this "
                   "factor of the best")
    p.add_argument("--max-candidates", type=int, default=40, help="most candidates simulated")
    p.add_argument("--rate", type=float, default=1000.0, help="IMU sample rate (Hz)")
    p.add_argument("--seed", type=int, default=0, help="seed of the IMU draws")
    p.add_argument("--threads", type=int, default=None, help="numba threads (default: all cores)")
    p.add_argument("--out", default="design", help="output folder")
    p.set_defaults(func=run)
    return p


def design_config(options: dict, *, rate_hz: float = 1000.0, seed: int = 0) -> dict:
    """A config with a design block from keyword options (the names of :data:`_OPTIONS`; None = default)."""
    from .errors import check_range

    rate_hz = check_range("rate_hz", rate_hz, 0.0, 1e5, lo_open=True, unit="Hz")
    block = {k: v for k, v in options.items() if k in _OPTIONS and v is not None}
    unknown = sorted(set(options) - set(_OPTIONS))
    if unknown:
        raise ConfigError("design", unknown[0], "one of " + ", ".join(_OPTIONS))
    return {"seed": int(seed), "rate_hz": float(rate_hz), "error_rate_hz": min(100.0, float(rate_hz) / 2),
            "timeseries_rate_hz": min(10.0, float(rate_hz) / 2), "design": block}


#: Config fields (prefixes) that are not design.<key> but come from one option.
_FIELD_OPTIONS = (("imu_models.design_imu", "imu"), ("imu", "imu"), ("studies.design.duration_s", "duration"),
                  ("studies.design.rate_hz", "rate"), ("rate_hz", "rate"), ("seed", "seed"))


def _cli_field(exc: ConfigError) -> ConfigError:
    """A config error as the option that set it (design.budget_runs -> --budget-runs, imu -> --imu)."""
    head, _, rest = exc.field.partition(".")
    if head == "design" and rest:
        key = rest.split(".")[0].split("[")[0]
        name = {"trajectories": "trajectory", "duration_s": "duration"}.get(key, key)
    else:
        name = next((opt for prefix, opt in _FIELD_OPTIONS if exc.field == prefix
                     or exc.field.startswith(prefix + ".")), None)
        if name is None:
            return exc
    return ConfigError(f"--{name.replace('_', '-')}", exc.value, exc.allowed)


def _decisions(study_dir: Path) -> list:
    from . import sequential

    out, r = [], 0
    while True:
        d = sequential.read_decision(sequential.decision_path(study_dir, r))
        out.append(d)
        if d["next_round"] is None:
            return out
        r = d["next_round"]


def check_design(raw: dict) -> tuple[dict, dict]:
    """(validated config, {study: plan}) of a design config: every check before anything is written."""
    from . import candidates, preflight

    return preflight.study_plans(raw, [candidates.DESIGN_STUDY])


def run_design(raw: dict, out, threads=None, log=None, checked: tuple | None = None):
    """Run a design config (a ``design`` block) into ``out``: rounds, then every output; returns the ranking.
    Progress goes to ``log`` (default: stderr); ``checked``: what :func:`check_design` returned for ``raw``."""
    import yaml

    from . import batch_cli, candidates, design_report
    from .fileio import atomic_write_text, make_folder

    log = sys.stderr if log is None else log
    cfg, plans = check_design(raw) if checked is None else checked
    table = candidates.candidate_table(candidates.design_spec(cfg))
    counts = table.status.value_counts()
    print(f"crmsim design: {len(table)} candidates within the limits: "
          + ", ".join(f"{int(counts.get(s, 0))} {s}" for s in candidates.STATUSES), file=log)
    out = Path(out)
    make_folder(out, "out")
    atomic_write_text(out / "design.yaml", yaml.safe_dump(raw, sort_keys=False), "out")
    study_dir = out / candidates.DESIGN_STUDY
    args = SimpleNamespace(chunk=None, force=False, threads=threads)
    batch_cli.run_rounds(cfg, candidates.DESIGN_STUDY, plans[candidates.DESIGN_STUDY], study_dir, args)
    decision = _decisions(study_dir)[-1]
    from .results import load

    files = design_report.write_design(cfg, load(study_dir / "runs.parquet"), decision, out, out)
    print(f"crmsim design: {decision['state']}; ranking -> {files['ranking']}, report -> {files['html']}", file=log)
    return files["ranking_table"]


def run(args) -> int:
    from .errors import check_int

    if args.threads is not None:
        from .batch_cli import max_threads

        check_int("threads", args.threads, 1, max_threads())
    opts = {k: getattr(args, k, None) for k in _OPTIONS if k != "duration_s"}
    if args.duration is not None:
        opts["duration_s"] = {t: args.duration for t in args.trajectories}
    try:
        raw = design_config(opts, rate_hz=args.rate, seed=args.seed)
        checked = check_design(raw)
    except ConfigError as exc:
        raise _cli_field(exc) from None
    rank = run_design(raw, args.out, args.threads, checked=checked)
    shown = rank.head(15)
    ci = f"{100 * (1 - args.alpha):g}% CI"
    print(f"{'rank':>4}  {'candidate':<22}{'state':<14}{'objective':>12}{ci:>24}{'p_best':>8}{'runs':>8}")
    for r in shown.itertuples():
        print(f"{r.rank:>4}  {r.candidate:<22}{r.state:<14}{r.objective:>12.4g}"
              f"{f'[{r.ci_low:.4g}, {r.ci_high:.4g}]':>24}{r.p_best:>8.3f}{r.runs:>8}")
    cmds = (Path(args.out) / "recommended.txt").read_text().splitlines()
    print("recommended: " + cmds[0])
    return 0
