"""Grouped kernel arguments: named tuples of plain arrays and numbers (numba passes them as records).

The kernels' entry points take a handful of these instead of long positional lists, so that two arrays
of the same shape cannot be swapped silently and an added field changes one definition.  Each field is
what the kernels read it as (SI: s, rad, m, m/s; frames as in kernels.ins and kernels.truth).
"""
from collections import namedtuple

#: The true motion of one setting (crmsim.run.Truth): exact increments ``dth`` (rad) and ``dv`` (m/s) in S2
#: over each of n intervals, and at the n + 1 samples the Euler angles ``att`` (rad), velocity ``vel`` (ENU,
#: m/s), position ``pos`` (lat, lon rad, h m), the true platform angles ``enc`` (rad) and ``enc_nav``, the
#: angles the navigation reads (quantised and noisy encoders, or ``enc`` itself).
TruthArrays = namedtuple("TruthArrays", ["dth", "dv", "att", "vel", "pos", "enc", "enc_nav"])

#: Per-draw inputs, leading axis = draw: sensor matrices ``Mg``, ``Ma`` (I + scale factor + misalignment) and
#: biases ``bg`` (rad/s), ``ba`` (m/s^2), error parameters ``ep`` (kernels.ins EP_* layout), and the noise and
#: encoder-noise generator states ``rng_states``, ``enc_rngs`` (advanced in place).
DrawInputs = namedtuple("DrawInputs", ["Mg", "bg", "Ma", "ba", "ep", "rng_states", "enc_rngs"])

#: What every draw of a setting shares: sample interval ``h`` (s), Earth model flag ``model``, encoder model
#: ``enc_model`` (quantum A, B rad; noise sigma A, B rad), divergence bound ``div_bound_m`` (m), and the
#: error and time-series evaluation strides ``err_every``, ``ts_every`` (half-samples; 0 = no time series).
NavSettings = namedtuple("NavSettings", ["h", "model", "enc_model", "div_bound_m", "err_every", "ts_every"])

#: Outputs, written in place: ``ts_slot[d]`` (row of draw d in ``ts_t``/``ts_e``, -1 = none), the time series
#: ``ts_t`` (s) and ``ts_e`` (SI errors), and per draw ``stats`` (NQ x 3), ``status``, ``t_stop`` (s), ``n_ts``.
NavOutputs = namedtuple("NavOutputs", ["ts_slot", "ts_t", "ts_e", "stats", "status", "t_stop", "n_ts"])

#: The carrier's motion for kernels.truth.generate_truth: ``kind`` (KIND_SEGMENTS or KIND_BALLISTIC), the
#: segment table (start times s, speeds m/s, accelerations m/s^2, start attitudes and rates rad, rad/s), the
#: interior boundaries ``bnd`` (s), the ballistic parameters ``bp`` (BP_* layout) and the start position.
Motion = namedtuple("Motion", ["kind", "seg_t0", "seg_v0", "seg_a", "seg_att0", "seg_rate", "bnd", "bp", "pos0"])

#: One platform's angle program (kernels.truth.prog_angle, per segment): segment start times (s), angles (rad), rates
#: (rad/s), accelerations (rad/s^2), and the motor ripple (amplitude rad/s, frequency rad/s, phase rad).
PlatformProgram = namedtuple("PlatformProgram", ["t0", "th0", "w0", "acc", "ripple"])

#: The truth arrays generate_truth fills (n + 1 samples of att, vel, pos, enc; n intervals of dth, dv).
TruthOut = namedtuple("TruthOut", ["att", "vel", "pos", "enc", "dth", "dv"])
