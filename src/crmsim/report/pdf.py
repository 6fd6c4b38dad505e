"""The report's PDF, rendered from the same HTML: by WeasyPrint (:func:`write_pdf`) or, when WeasyPrint
cannot be imported, as plain text pages and one page per figure with matplotlib PdfPages
(:func:`write_pdf_fallback`, which reads the HTML with its own small parser)."""
from __future__ import annotations

import base64
import contextlib
import os
import warnings
from pathlib import Path

from ..fileio import atomic_write


@contextlib.contextmanager
def _fixed_source_date(epoch: str = "0"):
    """SOURCE_DATE_EPOCH set while the PDF is written, unless the caller set it.

    WeasyPrint subsets the fonts with fontTools, which stamps each subset's 'head'
    table with the current time unless SOURCE_DATE_EPOCH is set: without it two
    renderings of the same HTML differ in those bytes.
    """
    old = os.environ.get("SOURCE_DATE_EPOCH")
    if old is None:
        os.environ["SOURCE_DATE_EPOCH"] = epoch
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("SOURCE_DATE_EPOCH", None)


def write_pdf(html_text: str, path) -> str:
    """Render the HTML to a PDF with WeasyPrint (offline; no external resources); returns the engine used.

    The same HTML gives the same PDF bytes (no creation date; font subsets stamped
    with SOURCE_DATE_EPOCH, see :func:`_fixed_source_date`).

    Falls back to :func:`write_pdf_fallback` (matplotlib PdfPages, figures and plain
    text) when WeasyPrint cannot be imported.  Written atomically.
    """
    path = Path(path)
    try:
        with warnings.catch_warnings():
            # an optional system library (HarfBuzz subsetting) missing: fontTools subsets instead
            warnings.filterwarnings("ignore", message="HarfBuzz-Subset", category=DeprecationWarning)
            import weasyprint
    except (ImportError, OSError):
        weasyprint = None

    def render(tmp):
        with _fixed_source_date():
            if weasyprint is None:
                write_pdf_fallback(html_text, tmp)
            else:
                weasyprint.HTML(string=html_text, base_url=str(path.parent)).write_pdf(str(tmp))

    atomic_write(path, render)
    return "matplotlib" if weasyprint is None else f"weasyprint {weasyprint.__version__}"


class _TextAndImages:
    """Minimal HTML reader for the PDF fallback: headings, paragraphs, captions and data-URI images in order."""

    def __init__(self, html_text: str):
        from html.parser import HTMLParser

        items: list[tuple[str, str]] = []
        skip = {"style", "script", "table"}

        class P(HTMLParser):
            def __init__(self):
                super().__init__()
                self.depth_skip = 0
                self.buf: list[str] = []
                self.kind = "p"

            def flush(self):
                text = " ".join("".join(self.buf).split())
                if text:
                    items.append((self.kind, text))
                self.buf = []

            def handle_starttag(self, tag, attrs):
                if tag in skip:
                    self.depth_skip += 1
                if tag in ("h1", "h2", "h3", "p", "li", "figcaption"):
                    self.flush()
                    self.kind = tag
                if tag == "img" and not self.depth_skip:
                    src = dict(attrs).get("src", "")
                    if src.startswith("data:image/png;base64,"):
                        self.flush()
                        items.append(("img", src))

            def handle_endtag(self, tag):
                if tag in skip:
                    self.depth_skip = max(0, self.depth_skip - 1)
                if tag in ("h1", "h2", "h3", "p", "li", "figcaption"):
                    self.flush()
                    self.kind = "p"

            def handle_data(self, data):
                if not self.depth_skip:
                    self.buf.append(data)

        parser = P()
        parser.feed(html_text)
        parser.flush()
        self.items = items


def write_pdf_fallback(html_text: str, path) -> None:
    """A plain PDF from the report HTML with matplotlib PdfPages: text pages and one page per figure (A4)."""
    import io
    import textwrap

    import matplotlib.image as mpimg
    from matplotlib.backends.backend_pdf import PdfPages
    from matplotlib.figure import Figure

    items = _TextAndImages(html_text).items
    a4 = (8.27, 11.69)
    with PdfPages(str(path), metadata={"CreationDate": None}) as pdf:
        fig, y = None, 0.0

        def new_page():
            f = Figure(figsize=a4)
            return f, 0.95

        fig, y = new_page()
        for kind, value in items:
            if kind == "img":
                pdf.savefig(fig)
                fig = Figure(figsize=a4)
                ax = fig.add_axes([0.06, 0.3, 0.88, 0.65])
                ax.imshow(mpimg.imread(io.BytesIO(base64.b64decode(value.split(",", 1)[1])), format="png"))
                ax.axis("off")
                y = 0.27
                continue
            size = {"h1": 14, "h2": 12, "h3": 10}.get(kind, 8)
            lines = textwrap.wrap(value, 110 if size == 8 else 80)
            for line in lines:
                if y < 0.05:
                    pdf.savefig(fig)
                    fig, y = new_page()
                fig.text(0.06, y, line, fontsize=size, family="DejaVu Sans", va="top",
                         weight="bold" if kind.startswith("h") else "normal")
                y -= 0.018 * size / 8
            y -= 0.008
        pdf.savefig(fig)
