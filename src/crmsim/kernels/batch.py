"""Many draws of one setting through the navigation kernel, in parallel over draws (numba prange).

Each draw runs the very same ``navigate`` as the single-run path, on its own
noise state, so batch results equal single-run results bit for bit whatever
the thread count or chunking.
"""
import numpy as np
from numba import prange

from .._jit import njit
from .ins import NQ, navigate


@njit(parallel=True)
def navigate_many(dth, dv, att, vel, pos, enc, enc_nav, h, model, Mg, bg, Ma, ba, ep, rng_states,
                  enc_model, enc_rngs, div_bound_m, err_every, ts_every, ts_slot, ts_t, ts_e, stats, status,
                  t_stop, n_ts):
    """Navigate D draws (leading axis of Mg, bg, Ma, ba, ep, rng_states, stats, ...).

    ts_slot[d] >= 0 selects the time-series buffers ts_t[slot], ts_e[slot] for draw d.
    """
    D = Mg.shape[0]
    dummy_t = np.zeros(1)
    dummy_e = np.zeros((1, NQ))
    for d in prange(D):
        slot = ts_slot[d]
        if slot >= 0:
            st, ts_end, nts = navigate(dth, dv, att, vel, pos, enc, enc_nav, h, model, Mg[d], bg[d], Ma[d], ba[d],
                                       ep[d], rng_states[d], enc_model, enc_rngs[d], div_bound_m, err_every,
                                       ts_every, ts_t[slot],
                                       ts_e[slot], stats[d])
        else:
            st, ts_end, nts = navigate(dth, dv, att, vel, pos, enc, enc_nav, h, model, Mg[d], bg[d], Ma[d], ba[d],
                                       ep[d], rng_states[d], enc_model, enc_rngs[d], div_bound_m, err_every, 0,
                                       dummy_t, dummy_e, stats[d])
        status[d] = st
        t_stop[d] = ts_end
        n_ts[d] = nts
