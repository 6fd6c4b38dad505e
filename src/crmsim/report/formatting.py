"""Numbers, K values, p-values and intervals as the report's text shows them, and the measures' short
headings.

The captions, the claim sentences and the table cells all format through these, so one number
reads the same wherever the report quotes it.
"""
from __future__ import annotations

import math


def num(x, sig: int = 3) -> str:
    """A number with `sig` significant digits in plain notation ('5.43', '0.0123', '1234'); 'n/a' if not finite."""
    try:
        x = float(x)
    except (TypeError, ValueError):
        return "n/a"
    if not math.isfinite(x):
        return "n/a"
    if x == 0:
        return "0"
    digits = max(0, sig - 1 - int(math.floor(math.log10(abs(x)))))
    text = f"{x:.{min(digits, 12)}f}"
    return "0" if float(text) == 0 else text


def k_text(k) -> str:
    """K as a short text ('2', '0.5', '-1/3' shown as '-0.333'); K = 0 is marked SRM."""
    k = float(k)
    s = f"{k:.3g}"
    return f"{s} (SRM)" if k == 0 else s


def p_text(p) -> str:
    p = float(p)
    if not math.isfinite(p):
        return "n/a"
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


def ci_text(median, lo, hi, unit: str) -> str:
    """'5.43 m [CI 4.9–6.01]'."""
    return f"{num(median)} {unit} [CI {num(lo)}–{num(hi)}]"


def _rate_text(w) -> str:
    return f"{float(w):g} deg/s"


def _short(x) -> str:
    """K or a rate for display: 3 significant digits ('0.333', '2', '-4')."""
    return f"{float(x):.3g}"


#: Short column headings of the measures in the verdict matrix.
MEASURE_SHORT = {
    "horizontal_position_final": "horizontal position, final (m)",
    "vertical_position_final_abs": "|vertical position|, final (m)",
    "roll_max_abs": "max |roll| (deg)",
    "pitch_max_abs": "max |pitch| (deg)",
    "yaw_max_abs": "max |yaw| (deg)",
    "velocity_final": "|velocity|, final (m/s)",
}
