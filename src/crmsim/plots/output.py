"""Writing and releasing figures: PNG and PDF byte-for-byte reproducibly (:func:`save_figure`), an inline
SVG for HTML reports (:func:`figure_svg`), both with the layout frozen at their first draw, and :func:`close`."""
from __future__ import annotations

import io
import sys
from pathlib import Path

import matplotlib
from matplotlib.figure import Figure

from ..fileio import atomic_write


#: rcParams for reproducible files.
_SAVE_RC = {"svg.hashsalt": "crmsim", "svg.fonttype": "path", "pdf.fonttype": 42}


def _atomic_savefig(fig: Figure, path: Path, fmt: str, **kwargs) -> None:
    atomic_write(path, lambda tmp: fig.savefig(tmp, format=fmt, **kwargs))


def _save_frozen(fig: Figure, saves) -> None:
    """Run ``saves`` (callables drawing the figure) in order, the layout frozen from the first draw on.

    matplotlib's constrained layout moves axes by ~1e-6 points on every draw, so successive saves of
    one figure would differ in their last digits.  The first save's own draw computes the layout,
    which the others and any later save then keep (set a layout engine again to re-enable it); a
    figure whose layout is frozen already draws as it is.
    """
    first, *rest = saves
    first()
    engine = fig.get_layout_engine()
    if engine is not None and type(engine).__name__ != "PlaceHolderLayoutEngine":
        fig.set_layout_engine("none")
    for save in rest:
        save()


def save_figure(fig: Figure, stem_path, dpi: int = 150) -> list[Path]:
    """Write ``<stem>.png`` (dpi) and ``<stem>.pdf``, reproducibly; returns the two paths.

    The layout is frozen at the PNG's draw (:func:`_save_frozen`), svg.hashsalt is
    fixed and the PDF carries no creation date, so saving the same figure twice, or
    the same plot built again from the same data, gives identical bytes.  Files are
    written atomically (temporary name + rename).
    """
    stem = Path(stem_path)
    if stem.suffix.lower() in (".png", ".pdf", ".svg"):
        stem = stem.with_suffix("")
    png, pdf = stem.parent / (stem.name + ".png"), stem.parent / (stem.name + ".pdf")
    with matplotlib.rc_context(_SAVE_RC):
        _save_frozen(fig, [lambda: _atomic_savefig(fig, png, "png", dpi=dpi, metadata={"Software": None}),
                           lambda: _atomic_savefig(fig, pdf, "pdf", metadata={"CreationDate": None})])
    return [png, pdf]


def figure_svg(fig: Figure) -> str:
    """The figure as a reproducible SVG string (for inline HTML reports; layout frozen as in save_figure)."""
    buf = io.BytesIO()
    with matplotlib.rc_context(_SAVE_RC):
        _save_frozen(fig, [lambda: fig.savefig(buf, format="svg", metadata={"Date": None})])
    return buf.getvalue().decode("utf-8")


def close(fig: Figure) -> None:
    """Release a figure (also from pyplot's registry if pyplot happens to manage it)."""
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:
        pyplot.close(fig)
    fig.clear()

