"""Reading the generated report HTML in tests: sections, images, figures, verdict rows and matrix cells."""
from __future__ import annotations

import math
from html.parser import HTMLParser


class Doc(HTMLParser):
    """Collects section ids, images, figures, verdict rows (data attributes + reason), matrix cells,
    h2 texts and references to anything outside the file (links, scripts, http anchors)."""

    def __init__(self, text):
        super().__init__(convert_charrefs=True)
        self.sections, self.imgs, self.figures, self.rows, self.cells, self.external = [], [], [], [], [], []
        self.h2 = []
        self._reason = self._h2 = None
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "section":
            self.sections.append(a.get("id"))
        elif tag == "img":
            self.imgs.append(a.get("src", ""))
        elif tag == "figure":
            self.figures.append(a.get("id"))
        elif tag == "tr" and "verdict-row" in (a.get("class") or ""):
            self.rows.append({k[5:]: v for k, v in a.items() if k.startswith("data-")})
        elif tag == "td" and a.get("class") == "reason":
            self._reason = []
        elif tag == "td" and a.get("class") == "vcell":
            self.cells.append({k[5:]: v for k, v in a.items() if k.startswith("data-")})
        elif tag == "h2":
            self._h2 = []
        if tag in ("link", "script") or (tag == "a" and a.get("href", "#").startswith("http")):
            self.external.append((tag, a))

    def handle_endtag(self, tag):
        if tag == "td" and self._reason is not None:
            self.rows[-1]["reason"] = "".join(self._reason)
            self._reason = None
        if tag == "h2" and self._h2 is not None:
            self.h2.append("".join(self._h2))
            self._h2 = None

    def handle_data(self, data):
        for buf in (self._reason, self._h2):
            if buf is not None:
                buf.append(data)


def cell_text(x) -> str:
    """A table value as the report writes it into data attributes (floats to 17 digits, NaN empty)."""
    if isinstance(x, float):
        return "" if not math.isfinite(x) else format(x, ".17g")
    return str(x)
