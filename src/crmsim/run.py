"""One run: truth for a (trajectory, scheme, rate), then navigation of one IMU draw.

``build_truth`` is shared by every draw of a setting (the batch engine reuses
it); ``navigate_draw`` corrupts the ideal increments with one draw's errors and
navigates them; ``simulate`` does both for one run.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from . import earth, metrics
from .errors import ConfigError, check_range
from .imu import IDEAL, ImuDraw, ImuSpec, draw_imu, sensor_matrix
from .kernels import ins as kins
from .kernels import lanes as klanes
from .kernels import records as krec
from .kernels import truth as ktruth
from .platform import Scheme
from .process import share_out
from .trajectory import Trajectory
from .warmup import run_lanes_from_cache, start_lanes_compile

if TYPE_CHECKING:                      # pandas only for a single run's time series: a chunk job never imports it
    import pandas as pd

DEFAULT_RATE_HZ = 1000.0
DEFAULT_DIVERGENCE_M = 1.0e6
#: Errors (statistics, divergence) are evaluated at this rate (Hz) plus at the last epoch.  100 Hz
#: resolves the 7 Hz projectile spin in maxabs to ~2 %; evaluating them at every epoch would
#: cost more than the navigation itself.
DEFAULT_ERROR_RATE_HZ = 100.0
STATUS_NAMES = {kins.STATUS_OK: "ok", kins.STATUS_DIVERGED: "diverged"}


@dataclass
class Truth:
    """True motion at the IMU samples and the exact (error-free) IMU increments.

    att (n+1, 3): pitch, roll, yaw of C_b^n (rad); vel (n+1, 3) ENU m/s;
    pos (n+1, 3): lat rad, lon rad, h m; enc (n+1, 2): alpha, beta (rad);
    dth, dv (n, 3): increments over [t_k, t_k+1] in S2 (rad, m/s).
    """

    trajectory: Trajectory
    scheme: Scheme
    rate_hz: float
    earth: str
    att: np.ndarray
    vel: np.ndarray
    pos: np.ndarray
    enc: np.ndarray
    dth: np.ndarray
    dv: np.ndarray
    flight_time: float | None = None  # ballistic: time back at launch height (s)

    @property
    def h(self) -> float:
        return 1.0 / self.rate_hz

    @property
    def n(self) -> int:
        return self.dth.shape[0]

    @property
    def duration(self) -> float:
        return self.n * self.h

    @property
    def t(self) -> np.ndarray:
        return np.arange(self.n + 1) * self.h


def _ballistic_params(tr: Trajectory) -> np.ndarray:
    bp = np.zeros(ktruth.N_BP)
    p = tr.projectile
    bp[ktruth.BP_MASS] = p.mass
    bp[ktruth.BP_CDS] = p.drag_coefficient * p.reference_area
    bp[ktruth.BP_P_REF] = tr.pressure
    bp[ktruth.BP_T_REF] = tr.temperature
    bp[ktruth.BP_H_REF] = tr.start.h
    bp[ktruth.BP_SPIN0] = p.spin
    bp[ktruth.BP_SPIN_DECAY] = p.spin_decay
    bp[ktruth.BP_GAMMA0] = tr.start.roll
    bp[ktruth.BP_DRAG_ON] = 1.0 if tr.drag else 0.0
    return bp


@functools.lru_cache(maxsize=4)
def _ballistic_flight(V0: tuple, pos0: tuple, h: float, n_max: int, model: int, bp: tuple):
    """The RK4 flight (vel, pos: read-only float64[n_max + 1, 3], n, impact time) of a ballistic
    trajectory.  It does not depend on the platform scheme, so the settings of a chunk (every K and
    scheme of one trajectory) share one integration instead of repeating it (~20 ms each at 1 kHz)."""
    vel = np.zeros((n_max + 1, 3))
    pos = np.zeros((n_max + 1, 3))
    n, t_imp = ktruth.ballistic_integrate(np.array(V0), np.array(pos0), h, n_max, model, np.array(bp), vel, pos)
    vel.setflags(write=False)
    pos.setflags(write=False)
    return vel, pos, n, t_imp


def check_rate(rate_hz) -> float:
    return check_range("rate", rate_hz, 0.0, 1e5, lo_open=True, unit="Hz")


#: Resident memory of one run per IMU sample (bytes): truth, shared flight and navigation buffers
#: (measured: ~200 B per sample for `crmsim simulate`; with 25 % margin).
RUN_BYTES_PER_SAMPLE = 256
#: Extra memory per sample of `--save-imu` (the export table and its attitude matrices; measured ~900 B).
IMU_EXPORT_BYTES_PER_SAMPLE = 1152


def available_memory_bytes() -> int:
    """Memory the machine can give this process now (MemAvailable; total memory where /proc is absent)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    import os

    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def check_memory(samples: float, bytes_per_sample: float, field: str = "rate x duration", copies: int = 1) -> None:
    """Refuse up front a run whose sample count would need more memory than the machine has."""
    need = float(samples) * bytes_per_sample * max(1, copies)
    have = available_memory_bytes()
    if need > have:
        limit = int(have / (bytes_per_sample * max(1, copies)))
        raise ConfigError(field, f"{samples:.4g} samples", f"at most {limit:.3g} samples per run here "
                          f"({need / 2**30:.1f} GiB needed, {have / 2**30:.1f} GiB available)")


def sample_count(trajectory: Trajectory, rate_hz: float, duration: float | None = None,
                 earth_model: str = "full") -> int:
    """IMU samples of a run, with the same checks as :func:`build_truth` (memory, ballistic flight time).

    Cheap: segment trajectories need no integration; a ballistic flight is integrated once per
    (trajectory, rate, Earth model) and kept for the truth that follows.
    """
    rate_hz = check_rate(rate_hz)
    if duration is not None:
        duration = check_range("duration", duration, 0.0, 1e5, lo_open=True, unit="s")
    if trajectory.kind == "segments":
        tr = trajectory if duration is None else trajectory.with_duration(duration)
        length = tr.segment_arrays()[0][-1]
        n = int(math.floor(length * rate_hz + 1e-9))
        check_memory(n, RUN_BYTES_PER_SAMPLE)
        if n < 1:
            raise ConfigError("duration", length, f">= one sample interval ({1.0 / rate_hz} s)")
        return n
    return _ballistic_samples(trajectory, rate_hz, duration, earth.model_flag(earth_model))[0]


def _ballistic_samples(tr: Trajectory, rate_hz: float, duration, model):
    """(n, vel, pos, flight_time) of a ballistic flight, the flight integrated once (cached)."""
    h = 1.0 / rate_hz
    t_max = tr.max_duration if duration is None else min(duration, tr.max_duration)
    n_max = int(math.floor(t_max * rate_hz + 1e-9))
    check_memory(n_max, RUN_BYTES_PER_SAMPLE)
    st = tr.start
    cp, sp = math.cos(st.yaw), math.sin(st.yaw)
    ct, stt = math.cos(st.pitch), math.sin(st.pitch)
    V0 = st.speed * np.array([-sp * ct, cp * ct, stt])
    pos0 = (st.lat, st.lon, st.h)
    vel, pos, n, t_imp = _ballistic_flight(tuple(V0), pos0, h, n_max, model, tuple(_ballistic_params(tr)))
    flight_time = t_imp if t_imp > 0 else None
    if duration is not None and duration > n * h + h and flight_time is not None:
        raise ConfigError("duration", duration, f"<= the flight time {flight_time:.3f} s of trajectory {tr.name}")
    return n, vel, pos, flight_time


class _TrackCache:
    """The tracks of the last few trajectories built (kernels.truth.generate_truth's ``track``: attitude,
    velocity, position and the Earth and air terms at the samples), keyed by everything they depend on.

    A chunk's settings are every scheme, rate and K of one trajectory in turn, and its truths differ only
    in the platform programs: with the track kept, the RK4 position chain (most of a moving trajectory's
    truth) runs once per trajectory.  Never handed out (truths get copies; the kernel only reads the
    table), so nothing writes on it; thread-safe (a chunk builds truths on threads).
    """

    def __init__(self, size: int = 2):
        import collections
        import threading

        self.size = size
        self.hits = 0
        self._items: collections.OrderedDict = collections.OrderedDict()
        self._lock = threading.Lock()

    @staticmethod
    def key(motion: krec.Motion, vel0: np.ndarray, h: float, n: int, model: int, decoupled: bool) -> bytes:
        """Everything a track depends on (vel0: a flight's first velocity, with ``bp`` and ``pos0`` its
        integration's inputs)."""
        import hashlib

        digest = hashlib.sha256(repr((int(motion.kind), h, n, model, bool(decoupled))).encode())
        for a in (motion.seg_t0, motion.seg_v0, motion.seg_a, motion.seg_att0, motion.seg_rate, motion.bnd,
                  motion.bp, motion.pos0, vel0):
            digest.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
            digest.update(repr(np.shape(a)).encode())
        return digest.digest()

    def get(self, key: bytes):
        with self._lock:
            item = self._items.get(key)
            if item is not None:
                self._items.move_to_end(key)
                self.hits += 1
            return item

    def put(self, key: bytes, arrays: tuple) -> None:
        """Keep copies of (att, vel, pos) and the sample table itself: the truth's arrays are its caller's,
        the table (which the kernel then only reads) is this cache's alone."""
        att, vel, pos, samp = arrays
        if self.too_big(sum(a.nbytes for a in arrays)):
            return
        kept = (np.array(att), np.array(vel), np.array(pos), samp)
        with self._lock:
            self._items[key] = kept
            self._items.move_to_end(key)
            while len(self._items) > self.size:
                self._items.popitem(last=False)

    @staticmethod
    def too_big(nbytes: int) -> bool:
        """A track is not kept where it would take more than a tenth of the memory available now: a run
        near the limit of check_memory must not need room for its own copy on top."""
        return nbytes > available_memory_bytes() / 10

    def clear(self) -> None:
        with self._lock:
            self._items.clear()


_tracks = _TrackCache()


def build_truth(trajectory: Trajectory, scheme: Scheme, rate_hz: float = DEFAULT_RATE_HZ,
                duration: float | None = None, earth_model: str = "full") -> Truth:
    """Generate the truth and the exact IMU increments for one (trajectory, scheme, rate)."""
    rate_hz = check_rate(rate_hz)
    model = earth.model_flag(earth_model)
    if duration is not None:
        duration = check_range("duration", duration, 0.0, 1e5, lo_open=True, unit="s")
    h = 1.0 / rate_hz
    st = trajectory.start
    pos0 = np.array([st.lat, st.lon, st.h])
    bp = _ballistic_params(trajectory)
    flight_time = None
    if trajectory.kind == "segments":
        tr = trajectory if duration is None else trajectory.with_duration(duration)
        seg_t0, v0, acc, att0, rate, bnd = tr.segment_arrays()
        n = sample_count(tr, rate_hz)
        kind = ktruth.KIND_SEGMENTS
        flight = None
        vel0 = np.zeros((1, 3))
    else:
        tr = trajectory
        seg_t0, v0, acc = np.zeros(2), np.zeros(1), np.zeros(1)
        att0, rate, bnd = np.zeros((1, 3)), np.zeros((1, 3)), np.zeros(0)
        n, *flight, flight_time = _ballistic_samples(tr, rate_hz, duration, model)
        vel0 = flight[0][:1]
        kind = ktruth.KIND_BALLISTIC
    enc = np.zeros((n + 1, 2))
    dth = np.zeros((n, 3))
    dv = np.zeros((n, 3))
    prog_a, prog_b, switches = scheme.programs(n * h)
    if switches.size:
        bnd = np.unique(np.concatenate([bnd, switches]))
    _check_switch_density(bnd, h)
    motion = krec.Motion(kind, seg_t0, v0, acc, att0, rate, bnd, bp, pos0)
    track_key = _TrackCache.key(motion, vel0, h, n, model, scheme.decoupled)
    track = _tracks.get(track_key)
    if track is None:
        rows = ktruth.TRACK_ROWS if kind == ktruth.KIND_SEGMENTS else ktruth.N_SAMPLE_ROWS
        samp = np.zeros((rows, n + 1))
        att = np.zeros((n + 1, 3))
        if flight is None:                 # a segment trajectory: the kernel computes them
            vel, pos = np.zeros((n + 1, 3)), np.zeros((n + 1, 3))
        else:                              # the flight's samples (its cache's arrays: copies)
            vel, pos = (a[: n + 1].copy() for a in flight)
    else:
        # copies of the kept track, allocated and filled at once: the truth's arrays are its caller's
        att, vel, pos = (np.array(a) for a in track[:3])
        samp = track[3]
    ktruth.generate_truth(motion, h, n, model, krec.PlatformProgram(*prog_a, scheme.motor_a.ripple),
                          krec.PlatformProgram(*prog_b, scheme.motor_b.ripple), scheme.decoupled, track is not None,
                          samp, krec.TruthOut(att, vel, pos, enc, dth, dv))
    if track is None:
        _tracks.put(track_key, (att, vel, pos, samp))
    return Truth(tr, scheme, rate_hz, earth_model, att, vel, pos, enc, dth, dv, flight_time)


def _check_switch_density(bnd: np.ndarray, h: float) -> None:
    """The truth kernel integrates a sample interval in at most MAX_PIECES_PER_SAMPLE smooth pieces."""
    if bnd.size:
        most = int(np.bincount(np.floor(bnd / h).astype(np.int64)).max())
        if most >= ktruth.MAX_PIECES_PER_SAMPLE:
            raise ConfigError("scheme", f"{most} segment switches (trajectory and platform programs) within one "
                              f"{1e3 * h:g} ms sample",
                              f"fewer than {ktruth.MAX_PIECES_PER_SAMPLE} per sample: program segments (custom "
                              f"durations, reversal ramps) of at least 1/{ktruth.MAX_PIECES_PER_SAMPLE} of a sample")


def encoder_model(scheme: Scheme) -> np.ndarray:
    """Kernel encoder vector: quantum A, B (rad; 0 = none), noise sigma A, B (rad)."""
    return np.array([scheme.encoder_a.quantum, scheme.encoder_b.quantum, scheme.encoder_a.noise,
                     scheme.encoder_b.noise])


def encoder_seed(draw: ImuDraw) -> np.ndarray:
    """The encoder-noise stream of a draw (separate from the IMU noise stream)."""
    from .imu import encoder_noise_seed
    return encoder_noise_seed(draw.seed_study, draw.draw)


def error_params(d: ImuDraw, h: float) -> np.ndarray:
    """Kernel error-parameter vector (EP_* layout) for one draw at sample interval h."""
    ep = np.zeros(kins.N_EP)
    ep[kins.EP_SIG_GW] = d.gyro_white * math.sqrt(h)
    ep[kins.EP_SIG_AW] = d.accel_white * math.sqrt(h)
    ep[kins.EP_GM_G_PHI] = math.exp(-h / d.gyro_bias_corr_time)
    ep[kins.EP_GM_G_SIG] = d.gyro_bias_instability
    ep[kins.EP_GM_A_PHI] = math.exp(-h / d.accel_bias_corr_time)
    ep[kins.EP_GM_A_SIG] = d.accel_bias_instability
    return ep


@dataclass
class RunResult:
    stats: dict
    status: str
    t_stop: float
    samples: int
    duration: float
    timeseries: pd.DataFrame | None = None
    draw: ImuDraw | None = None
    stats_si: np.ndarray = field(default=None, repr=False)

    def to_json_dict(self) -> dict:
        out = dict(self.stats)
        out.update(duration_s=self.duration, samples=self.samples, status=self.status, t_stop_s=self.t_stop)
        return out


def error_every(rate_hz: float, error_rate_hz: float) -> int:
    """Navigation epochs (two samples each) between error evaluations."""
    error_rate_hz = check_range("error_rate", error_rate_hz, 0.0, rate_hz / 2, lo_open=True, unit="Hz")
    return max(1, int(round(rate_hz / 2 / error_rate_hz)))


#: Largest rotation (rad) of the IMU over one navigation update (two samples) the kernels accept:
#: their rotation-vector exponential is a series exact to rounding up to 1 rad (kernels.lanes).
MAX_UPDATE_ANGLE_RAD = 0.9


def check_update_angle(truth: Truth) -> float:
    """The largest |rotation| of the IMU over one navigation update; ConfigError naming rate_hz if too large."""
    dth = truth.dth
    m = dth.shape[0] // 2 * 2
    phi = dth[0:m:2] + dth[1:m:2]
    worst = float(np.sqrt((phi * phi).sum(axis=1)).max()) if m else 0.0
    if dth.shape[0] > m:
        worst = max(worst, float(np.linalg.norm(dth[-1])))
    if not worst <= MAX_UPDATE_ANGLE_RAD:
        need = truth.rate_hz * worst / MAX_UPDATE_ANGLE_RAD
        raise ConfigError("rate_hz", truth.rate_hz,
                          f">= {need:.0f} Hz for this motion (the IMU turns {worst:.2f} rad per two-sample update; "
                          f"at most {MAX_UPDATE_ANGLE_RAD} rad)")
    return worst


@dataclass
class LaneResults:
    """Per-draw outputs of ``navigate_draws`` (leading axis = draw)."""

    stats: np.ndarray        # (D, NQ, 3) final, signed max-abs, rms (SI)
    status: np.ndarray       # (D,) kins.STATUS_*
    t_stop: np.ndarray       # (D,) s
    n_ts: np.ndarray         # (D,) time-series rows written
    ts_slot: np.ndarray      # (D,) row of ts_t / ts_e, -1 = none
    ts_t: np.ndarray         # (slots, rows) s
    ts_e: np.ndarray         # (slots, rows, NQ) SI


def _noise_signature(ep: np.ndarray) -> tuple[bool, bool]:
    """(white noise, Gauss-Markov) flags of a draw, as the kernels decide them (ins.noise_setup)."""
    has_white, has_gm = kins.noise_setup(ep)[6:8]
    return bool(has_white), bool(has_gm)


def lane_tiles(signatures: list) -> np.ndarray:
    """Group draws into tiles of klanes.LANES draws sharing a noise signature (-1 pads a tile)."""
    L = klanes.LANES
    rows = []
    groups: dict = {}
    for d, sig in enumerate(signatures):
        groups.setdefault(sig, []).append(d)
    for members in groups.values():
        for i in range(0, len(members), L):
            row = members[i:i + L]
            rows.append(row + [-1] * (L - len(row)))
    return np.array(rows, dtype=np.int64).reshape(-1, L)


def navigate_draws(truth: Truth, draws: list, ts_mask=None, timeseries_rate_hz: float | None = None,
                   divergence_bound_m: float = DEFAULT_DIVERGENCE_M, error_rate_hz: float = DEFAULT_ERROR_RATE_HZ,
                   enc_nav: np.ndarray | None = None) -> LaneResults:
    """Navigate many draws through one truth in lock-step lanes (kernels.lanes), in parallel over tiles.

    Each draw's result depends on nothing but the draw (not on the other draws,
    their number or order, the tiling or the thread count): the single-run path
    is this function with one draw.  ts_mask[d] selects the draws whose error
    time series is recorded at ``timeseries_rate_hz``.
    """
    args, out = lane_kernel_args(truth, draws, ts_mask, timeseries_rate_hz, divergence_bound_m, error_rate_hz,
                                 enc_nav)
    _navigate_tiles(args)
    return out


def _navigate_tiles(args: tuple) -> None:
    """Run ``kernels.lanes.navigate_tiles`` over every tile of ``args`` (``lane_kernel_args``) on
    ``numba.get_num_threads()`` threads, which take the next tile as they finish one.

    Handed out one at a time, not split evenly in advance: on a shared host one core is often slower
    than the other for a while, and an even split makes the call wait for it (docs/performance.md,
    section 5).  A tile's result does not depend on its thread, so neither does the call's.
    """
    import numba

    kernel = klanes.navigate_tiles
    n_tiles = args[-1].shape[0]
    run_lanes_from_cache(kernel, *args, 0, 0)          # an empty span: the kernel loaded from the cache
    threads = min(numba.get_num_threads(), n_tiles)
    if threads <= 1:
        kernel(*args, 0, n_tiles)
    else:
        share_out(lambda t: kernel(*args, t, t + 1), n_tiles, threads)   # releases the GIL as it navigates


def lane_kernel_args(truth: Truth, draws: list, ts_mask=None, timeseries_rate_hz: float | None = None,
                     divergence_bound_m: float = DEFAULT_DIVERGENCE_M, error_rate_hz: float = DEFAULT_ERROR_RATE_HZ,
                     enc_nav: np.ndarray | None = None, epoch_truth: bool = True) -> tuple[tuple, LaneResults]:
    """The arguments of ``kernels.lanes.navigate_tiles`` for ``navigate_draws``, all but the span of tiles
    to run (``first, stop``; every tile: ``0, tiles.shape[0]``), and the results they fill.

    epoch_truth False: a placeholder of the right type for what the error epochs need of the truth, for
    looking the kernel up in numba's cache without running (or compiling) the kernel that computes it."""
    check_update_angle(truth)
    D = len(draws)
    h = truth.h
    # per-draw inputs stacked at once: a study passes every draw of a setting here, once per setting
    Mg = sensor_matrix(np.stack([d.gyro_scale_factor for d in draws]), np.stack([d.gyro_misalignment for d in draws]))
    Ma = sensor_matrix(np.stack([d.accel_scale_factor for d in draws]),
                       np.stack([d.accel_misalignment for d in draws]))
    bg = np.stack([d.gyro_bias for d in draws])
    ba = np.stack([d.accel_bias for d in draws])
    ep = np.stack([error_params(d, h) for d in draws])
    rng = np.stack([d.noise_seed.copy() for d in draws])
    enc = encoder_model(truth.scheme)
    # a draw's encoder stream (a SeedSequence each, most of this set-up's time) is read only where the
    # encoders are noisy (the kernel's enc_noise); elsewhere the kernel copies the words and never uses them
    enc_rng = (np.stack([encoder_seed(d) for d in draws]) if enc[2] > 0.0 or enc[3] > 0.0
               else np.zeros((D, klanes.STATE_WORDS), dtype=np.uint64))
    ts_mask = np.zeros(D, bool) if ts_mask is None or timeseries_rate_hz is None else np.asarray(ts_mask, bool)
    ts_every = 0
    n_ts_max = 1
    if ts_mask.any():
        ts_rate = check_range("timeseries_rate", timeseries_rate_hz, 0.0, truth.rate_hz / 2, lo_open=True, unit="Hz")
        ts_every = max(1, int(round(truth.rate_hz / 2 / ts_rate)))
        n_ts_max = truth.n // (2 * ts_every) + 3
    ts_slot = np.full(D, -1, dtype=np.int64)
    ts_slot[ts_mask] = np.arange(int(ts_mask.sum()))
    n_slots = max(1, int(ts_mask.sum()))
    out = LaneResults(stats=np.zeros((D, kins.NQ, 3)), status=np.zeros(D, dtype=np.int64), t_stop=np.zeros(D),
                      n_ts=np.zeros(D, dtype=np.int64), ts_slot=ts_slot, ts_t=np.zeros((n_slots, n_ts_max)),
                      ts_e=np.zeros((n_slots, n_ts_max, kins.NQ)))
    tiles = lane_tiles([_noise_signature(e) for e in ep])
    settings = krec.NavSettings(h, earth.model_flag(truth.earth), enc, float(divergence_bound_m),
                                error_every(truth.rate_hz, error_rate_hz), ts_every)
    enc_nav = truth.enc if enc_nav is None else enc_nav
    # what an error epoch needs of the truth is the same for every draw: computed once per setting
    ET = (klanes.error_epoch_truth(truth.att, truth.vel, truth.pos, enc_nav, enc, truth.n, settings.err_every,
                                   settings.ts_every) if epoch_truth else np.zeros((1, klanes.NET)))
    args = (krec.TruthArrays(truth.dth, truth.dv, truth.att, truth.vel, truth.pos, truth.enc,
                             enc_nav),
            krec.DrawInputs(Mg, bg, Ma, ba, ep, rng, enc_rng), settings,
            krec.NavOutputs(ts_slot, out.ts_t, out.ts_e, out.stats, out.status, out.t_stop, out.n_ts), ET, tiles)
    return args, out


def navigate_draw(truth: Truth, draw: ImuDraw, timeseries_rate_hz: float | None = None,
                  divergence_bound_m: float = DEFAULT_DIVERGENCE_M, enc_nav: np.ndarray | None = None,
                  error_rate_hz: float | None = None) -> RunResult:
    """Navigate one draw through a prepared truth; statistics and optional decimated time series.

    error_rate_hz None: DEFAULT_ERROR_RATE_HZ, or half the IMU rate where that is lower (a 100 Hz IMU
    evaluates its errors at 50 Hz), as a study's config must set it."""
    if error_rate_hz is None:
        error_rate_hz = min(DEFAULT_ERROR_RATE_HZ, truth.rate_hz / 2)
    res = navigate_draws(truth, [draw], ts_mask=[timeseries_rate_hz is not None],
                         timeseries_rate_hz=timeseries_rate_hz, divergence_bound_m=divergence_bound_m,
                         error_rate_hz=error_rate_hz, enc_nav=enc_nav)
    stats = res.stats[0]
    ts = None
    if timeseries_rate_hz is not None:
        import pandas as pd

        n_ts = int(res.n_ts[0])
        vals = res.ts_e[0, :n_ts] * metrics.timeseries_scale()
        ts = pd.DataFrame(vals, columns=list(metrics.TIMESERIES_COLUMNS))
        ts.insert(0, "t", res.ts_t[0, :n_ts])
    return RunResult(metrics.stats_to_dict(stats), STATUS_NAMES[int(res.status[0])], float(res.t_stop[0]), truth.n,
                     truth.duration, ts, draw, stats)


def measured_increments(truth: Truth, draw: ImuDraw):
    """The corrupted increments exactly as ``navigate_draw`` sees them (same noise stream)."""
    out_dth = np.zeros_like(truth.dth)
    out_dv = np.zeros_like(truth.dv)
    kins.measure_increments(truth.dth, truth.dv, truth.h, draw.gyro_sensor_matrix(), draw.gyro_bias,
                            draw.accel_sensor_matrix(), draw.accel_bias, error_params(draw, truth.h),
                            draw.noise_seed.copy(), out_dth, out_dv)
    return out_dth, out_dv


def simulate(trajectory: Trajectory, scheme: Scheme, imu: ImuSpec = IDEAL, draw: int = 0, study_seed: int = 0,
             rate_hz: float = DEFAULT_RATE_HZ, duration: float | None = None, earth_model: str = "full",
             timeseries_rate_hz: float | None = None, divergence_bound_m: float = DEFAULT_DIVERGENCE_M) -> RunResult:
    """Simulate one run end to end (truth + IMU + navigation + errors + statistics)."""
    start_lanes_compile()
    truth = build_truth(trajectory, scheme, rate_hz, duration, earth_model)
    d = draw_imu(imu, study_seed, draw)
    res = navigate_draw(truth, d, timeseries_rate_hz, divergence_bound_m)
    res.truth = truth
    return res
