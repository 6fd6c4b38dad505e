"""Command-line interface: ``crmsim simulate``, ``crmsim theory`` (and more as they land).

Units at this boundary: deg/s for rotation rates, Hz, s, degrees in outputs
named ``*_deg``; everything else SI.  Bad input prints one line naming the
field and its allowed range, and exits with code 2.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import warnings

from .api import prepare_run
from .errors import ConfigError, CrmsimError, describe_oserror
from .fileio import check_output_path
from .platform import SCHEMES

EXIT_USAGE = 2
EXIT_IO = 1


def _float(field):
    def conv(s):
        try:
            v = float(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{field}: got {s!r}; allowed: a finite number") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{field}: got {s!r}; allowed: a finite number")
        return v
    return conv


def _k_value(s):
    """K as a float or a fraction such as 1/2 or -1/3 (crmsim.config.parse_k, as in a config file)."""
    from .config import parse_k

    try:
        return parse_k(s, "k")
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _add_simulate(sub):
    p = sub.add_parser(
        "simulate", help="simulate one run and print its error statistics",
        description=(
            "Simulate one run: true motion, the outputs of the rotating IMU, strapdown navigation and "
            "its errors. Rates in deg/s (--omega-r1, --omega-r2), K = omega_r2/omega_r1 (dimensionless, "
            "fractions like 1/2 allowed), IMU rate in Hz, durations in s. Statistics are printed as "
            "<quantity>_<final|maxabs|rms>_<unit>: attitude errors phiE/phiN/phiU in rad (ENU "
            "misalignment), Euler errors pitch/roll/yaw in deg, velocity errors vE/vN/vU/v3 in m/s, "
            "position errors pE/pN/pU in m, ph horizontal and p3 3-D norm in m. 'maxabs' is the signed "
            "value where |error| peaks."),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--trajectory", required=True,
                   help="built-in name (stationary, yaw_manoeuvre, accel_decel, ballistic) or a YAML file")
    p.add_argument("--scheme", required=True, choices=[k for k in SCHEMES if k != "custom"],
                   help="sins: platforms locked; srm: platform A only; crm: both platforms; *_reversing: the "
                        "platforms reverse every --reverse-every modulation periods")
    p.add_argument("--reverse-every", type=int, default=0, metavar="N",
                   help="modulation periods of dwell between reversals (the *_reversing schemes)")
    p.add_argument("--reverse-platforms", default=None, choices=["A", "B", "AB"],
                   help="which platforms reverse (default: AB for crm, A for srm)")
    p.add_argument("--accel", type=_float("accel"), default=0.0, metavar="DPS2",
                   help="motor angular acceleration between rates (deg/s^2; 0: ideal steps)")
    p.add_argument("--encoder-bits", type=int, default=0, metavar="BITS",
                   help="encoder quantisation of both platforms (bits per turn; 0: perfect)")
    p.add_argument("--encoder-noise", type=_float("encoder_noise"), default=0.0, metavar="ARCSEC",
                   help="encoder white noise of both platforms (arcsec)")
    p.add_argument("--omega-r1", type=_float("omega_r1"), default=None, help="platform A rate (deg/s)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--k", type=_k_value, default=None, help="K = omega_r2/omega_r1 (crm); write negative fractions attached: --k=-1/2")
    g.add_argument("--omega-r2", type=_float("omega_r2"), default=None, help="platform B rate (deg/s)")
    p.add_argument("--imu", default="ideal",
                   help="'ideal', a built-in spec (paper_table1, bias_only) or an IMU YAML file")
    p.add_argument("--draw", type=int, default=0, help="IMU draw id (fixes every constant and noise sample)")
    p.add_argument("--seed", type=int, default=0, help="study seed the draw is derived from")
    p.add_argument("--earth", default="full", choices=["full", "simplified"],
                   help="full: WGS-84, Earth and transport rate; simplified: the paper's (none, g constant)")
    p.add_argument("--rate", type=_float("rate"), default=1000.0, help="IMU sample rate (Hz)")
    p.add_argument("--duration", type=_float("duration"), default=None,
                   help="run length (s); default: the trajectory's own (ballistic: until impact)")
    p.add_argument("--spin", default="decoupled", choices=["decoupled", "strapped"],
                   help="decoupled: platform A cancels the body roll; strapped: IMU sees the spin")
    p.add_argument("--json", action="store_true", help="print one JSON object of run statistics")
    p.add_argument("--save-timeseries", metavar="F.parquet", default=None,
                   help="write the decimated error time series (t s, phi rad, dv m/s, dp m, d_pitch/roll/yaw deg)")
    p.add_argument("--timeseries-rate", type=_float("timeseries_rate"), default=10.0,
                   help="time-series rate (Hz)")
    p.add_argument("--save-imu", metavar="F.parquet", default=None,
                   help="write the navigated IMU increments (S2) and the truth at each sample")
    p.set_defaults(func=_cmd_simulate)


def _cmd_simulate(args) -> int:
    from . import imu as imu_mod
    from . import platform, run, warmup
    from .progress import stages

    for name in ("save_timeseries", "save_imu"):
        if getattr(args, name):                          # a bad output path is refused before the run, not after
            check_output_path(getattr(args, name), name)
    try:
        p = prepare_run(args.trajectory, args.scheme, omega_r1=args.omega_r1, k=args.k, omega_r2=args.omega_r2,
                        imu=args.imu, draw=args.draw, seed=args.seed, rate_hz=args.rate, duration=args.duration,
                        earth=args.earth, spin=args.spin, reverse_every=args.reverse_every,
                        reverse_platforms=args.reverse_platforms, accel_dps2=args.accel,
                        encoder_bits=args.encoder_bits, encoder_noise_arcsec=args.encoder_noise,
                        bytes_per_sample=run.RUN_BYTES_PER_SAMPLE
                        + (run.IMU_EXPORT_BYTES_PER_SAMPLE if args.save_imu else 0))
    except ConfigError as exc:
        if exc.field == "rate x duration":
            raise ConfigError("--rate x --duration", exc.value, exc.allowed) from None
        raise
    tr, sch, spec, rate, expected = p.trajectory, p.scheme, p.spec, p.rate_hz, p.samples
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", platform.InfeasibleSchemeWarning)
        platform.warn_if_infeasible(sch)
    for w in caught:
        print(f"crmsim: warning: {w.message}", file=sys.stderr)
    with stages(["truth", "navigation", "output"], enabled=expected > 2e6) as bar:
        warmup.start_lanes_compile()      # on a cold cache, alongside the truth's compile
        truth = run.build_truth(tr, sch, rate, args.duration, args.earth)
        bar.advance()
        d = imu_mod.draw_imu(spec, args.seed, args.draw)
        ts_rate = args.timeseries_rate if args.save_timeseries else None
        res = run.navigate_draw(truth, d, ts_rate)
        bar.advance()
        if args.save_timeseries:
            from .results import write_timeseries
            write_timeseries(res.timeseries, args.save_timeseries, "save_timeseries")
        if args.save_imu:
            from .results import write_imu_file
            write_imu_file(truth, d, args.save_imu, "save_imu")
        bar.advance()
    out = res.to_json_dict()
    if truth.flight_time is not None:
        out["flight_time_s"] = truth.flight_time
    if args.json:
        print(json.dumps(out, sort_keys=True))
    else:
        print(f"{tr.name}  {sch.label}  ({sch.spin_mode}, earth {args.earth}, {rate:g} Hz, imu {spec.name}, draw {args.draw})")
        print(f"duration {res.duration:.3f} s, {res.samples} samples, status {res.status}")
        if truth.flight_time is not None:
            print(f"flight time back to launch height: {truth.flight_time:.3f} s")
        from .metrics import QUANTITIES
        print(f"{'quantity':<10}{'final':>14}{'maxabs':>14}{'rms':>14}")
        for q, u, _ in QUANTITIES:
            print(f"{q + ' [' + u + ']':<10}" + "".join(f"{out[f'{q}_{s}_{u}']:>14.6g}" for s in ("final", "maxabs", "rms")))
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line (exit code 2), as all crmsim errors are."""

    def error(self, message):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="crmsim",
        description="Compound rotation modulation simulator for rotary semi-strapdown INS (SI inside; "
                    "deg, deg/s, deg/h, ppm, mg only at the boundary).")
    from . import __version__
    parser.add_argument("--version", action="version", version=f"crmsim {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    _add_simulate(sub)
    try:
        from . import theory_cli
        theory_cli.add_parser(sub)
    except ImportError:
        pass
    for extra in ("batch_cli", "design_cli"):
        try:
            mod = __import__(f"crmsim.{extra}", fromlist=["add_parser"])
            mod.add_parser(sub)
        except ImportError:
            pass
    return parser


def _flush_stdout() -> None:
    """Flush what a command printed, so that a full disk or closed pipe is reported here, not at exit."""
    try:
        sys.stdout.flush()
    except (OSError, ValueError) as exc:
        # later flushes (at interpreter exit) would fail again: point stdout at /dev/null
        import os
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        raise CrmsimError(f"stdout: {describe_oserror(exc)}") from None


def main(argv=None) -> int:
    """Run one command; bad input exits 2, an I/O failure 1, each with one line on stderr."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        func = getattr(args, "func", None)
        if func is None:
            parser.error(f"unknown command {args.command}")
        rc = func(args)
        _flush_stdout()
        return rc
    except CrmsimError as exc:
        print(f"crmsim: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except OSError as exc:                               # an I/O failure outside crmsim's own writers
        if getattr(exc, "filename", None):
            print(f"crmsim: error: {exc.filename!r}: {describe_oserror(exc)}", file=sys.stderr)
            return EXIT_IO
        # no file named: crmsim's own files all name theirs, so this was printing to stdout
        try:
            _flush_stdout()
        except CrmsimError:
            pass
        print(f"crmsim: error: stdout: {describe_oserror(exc)}", file=sys.stderr)
        return EXIT_IO
    except MemoryError:
        print("crmsim: error: out of memory (reduce --rate x --duration, draws or threads)", file=sys.stderr)
        return EXIT_IO
    except KeyboardInterrupt:
        print("crmsim: interrupted (finished chunk files are kept; run the same command again to resume)",
              file=sys.stderr)
        return 130
    finally:
        if argv is None:                     # a command-line process, about to exit (crmsim.process)
            from .process import freeze_heap
            freeze_heap()


if __name__ == "__main__":
    sys.exit(main())
