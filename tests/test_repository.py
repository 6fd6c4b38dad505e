"""The repository stands alone: no tracked file refers to anything outside it.

A user who clones the repository gets nothing else, so every path, link and document a tracked file
names must be inside the clone.  The rules, each with the false positives it must not raise:

1. A relative path that climbs out of its folder (two dots and a slash) must stay inside the
   repository when resolved from the folder of the file that names it, and never names the sibling
   folder ``shared`` next to a clone.  A rule file's ``script:`` one folder up, the conda env's
   editable install of the repository root and a docs page linking the README are fine, and so is a
   made-up path that stays inside (a test's hostile study name); a path into a folder beside the
   clone is not.  Two dots inside a URL or an ellipsis are not a path.
2. No absolute path into a machine- or user-specific location, i.e. below the top-level folders work,
   home, tmp, Users, mnt, scratch, root, private, var/tmp or var/folders, no Windows user folder and no
   file URL.  System paths that mean the same on every machine (the ``env`` shebang, the SLURM
   configuration under etc, the null device) are fine, and so is a web URL that happens to contain
   such a folder name.
3. Every file name ending in ``.md`` that a file mentions must be tracked (relative to the mentioning
   file, to the repository root, or, for a bare name, anywhere in the tree), and every relative link
   target in a Markdown file must be tracked.
4. No citation of the project documents that are not shipped: the design and conventions notes (by
   their capitalised names), a numbered section of the errata (a section sign or the word section
   after that word), or the task brief.  The corrections live in docs/corrections.md; the functions
   ``errata_*`` of tests/errata_oracles.py keep their names.
5. A tracked symbolic link points inside the repository.

A line that holds such a path on purpose, as data (a test feeding a hostile path to the code), says so
with the marker ``repository-check: allow`` and is skipped.

The first tests check that each rule fires on a bad line and stays quiet on the false positives;
the last ones apply the rules to every tracked file (this one included: the examples below are
assembled from pieces so that its own source breaks no rule).
"""
from __future__ import annotations

import os
import posixpath
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# Assembled from pieces so that this file does not break its own rules.
DOC = "docs/page" + ".md"                 # a Markdown page for the examples
_MACHINE_ROOTS = ["wo" "rk", "ho" "me", "tm" "p", "Us" "ers", "mn" "t", "scra" "tch", "ro" "ot", "priv" "ate",
                  "var/" "tmp", "var/" "folders"]
_ABSOLUTE = re.compile(r"(?<![\w.:/~-])/(?:" + "|".join(_MACHINE_ROOTS) + r")(?=/|\b)")
_WINDOWS = re.compile(r"\b[A-Za-z]:\\+(?:" + "Us" "ers" + r")\\")
_FILE_URL = re.compile("fi" "le://")
_CLIMBING = re.compile(r"(?<![\w./:-])((?:\.\./)+[\w.~/-]*|\.\.(?=[\s\"'`)]|$))")
_MD_NAME = re.compile(r"(?<![\w./:-])([\w./-]*\w\.md)\b")
_MD_LINK = re.compile(r"\]\(([^)\s]+)\)")
_SIBLING = re.compile(r"(?<![\w.])\.\./" + "sha" "red" + r"\b")
_ALLOW = "repository-check: " + "allow"
_DOCUMENTS = re.compile(r"\b(?:" + "DES" "IGN" + "|" + "CONVEN" "TIONS" + r")\b"
                        r"|(?i:\b" + "err" "ata" + r"\s+(?:§|section))"
                        r"|(?i:\bthe " + "br" "ief" + r"\b)")


class Tree:
    """The tracked files of the repository and the folders that hold them (repository-relative POSIX paths)."""

    def __init__(self, files):
        self.files = set(files)
        self.dirs = {"."} | {posixpath.dirname(f) or "." for f in self.files}
        for d in list(self.dirs):
            while d not in ("", "."):
                d = posixpath.dirname(d) or "."
                self.dirs.add(d)
        self.md_names = {posixpath.basename(f) for f in self.files if f.endswith(".md")}

    @staticmethod
    def leaves(rel: str) -> bool:
        """``rel`` (relative to the repository root) resolves to a place outside the repository."""
        rel = posixpath.normpath(rel)
        return rel == ".." or rel.startswith("../") or rel.startswith("/")

    def exists(self, rel: str) -> bool:
        """``rel`` (relative to the repository root) names a tracked file or a folder of tracked files."""
        rel = posixpath.normpath(rel)
        return not self.leaves(rel) and (rel in self.files or rel in self.dirs)


def findings(path: str, text: str, tree: Tree) -> list[str]:
    """Every breach of rules 1-4 in ``text``, the content of the tracked file ``path`` (repository-relative)."""
    here = posixpath.dirname(path)
    out = []
    for n, line in enumerate(text.splitlines(), 1):
        if _ALLOW in line:
            continue
        where = f"{path}:{n}: "
        for m in _SIBLING.finditer(line):
            out.append(where + "names the folder beside the clone: " + repr(line[m.start():m.start() + 40]))
        for m in _CLIMBING.finditer(line):
            target = m.group(1)
            if target.endswith(".") and not target.endswith(".."):
                target = target[:-1]            # the full stop of a sentence
            if tree.leaves(posixpath.join(here, target)):
                out.append(where + f"relative path {target!r} leaves the repository")
        for rx in (_ABSOLUTE, _WINDOWS, _FILE_URL):
            for m in rx.finditer(line):
                out.append(where + f"machine-specific absolute path at {line[m.start():m.start() + 40]!r}")
        links = {m.group(1).split("#", 1)[0] for m in _MD_LINK.finditer(line)} if path.endswith(".md") else set()
        for m in _MD_NAME.finditer(line):
            name = m.group(1)
            if name in links:
                continue                        # a link target: checked below
            if "/" in name:
                ok = tree.exists(posixpath.join(here, name)) or tree.exists(name)
            else:
                ok = name in tree.md_names
            if not ok:
                out.append(where + f"names the document {name!r}, which the repository does not contain")
        if path.endswith(".md"):
            for m in _MD_LINK.finditer(line):
                target = m.group(1).split("#", 1)[0]
                if not target or re.match(r"^[a-z][a-z0-9+.-]*:", target):
                    continue                    # in-page anchor, URL or mail address
                if not tree.exists(posixpath.join(here, target)):
                    out.append(where + f"link target {target!r} is not in the repository")
        for m in _DOCUMENTS.finditer(line):
            out.append(where + f"cites a document that is not shipped: {m.group(0)!r}")
    return list(dict.fromkeys(out))


def tracked() -> list[tuple[str, str]]:
    """(mode, path) of every file in the git index; skips when this is not a git checkout."""
    try:
        res = subprocess.run(["git", "ls-files", "-s", "-z"], cwd=ROOT, capture_output=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout (e.g. an installed package): nothing to scan")
    entries = []
    for rec in res.stdout.decode("utf-8", "replace").split("\0"):
        if rec:
            meta, path = rec.split("\t", 1)
            entries.append((meta.split()[0], path))
    return entries


def _text(path: str) -> str | None:
    p = ROOT / path
    if not p.is_file():
        return None                             # deleted in the working tree, not yet in the index
    data = p.read_bytes()
    if b"\0" in data[:8192]:
        return None                             # binary
    return data.decode("utf-8", "replace")


@pytest.fixture(scope="module")
def entries():
    return tracked()


@pytest.fixture(scope="module")
def tree(entries):
    return Tree(path for _, path in entries)


# ----------------------------------------------------------------------------- the rules fire, and only then


@pytest.mark.parametrize("path, line", [
    ("README.md", "see " + ".." + "/shared/paper/notes.txt"),
    ("workflow/rules/simulate.smk", 'script: "' + ".." + '/../../elsewhere/x.py"'),
    ("docs/extending.md", "the notes in " + ".." + "/shared/"),
    ("tests/test_x.py", "data = " + ".." + "/shared/x.csv"),
    (DOC, "one level up: " + ".." + "/.." + " and " + ".." + "/" + "README" + ".md."),
    ("src/crmsim/theory/model.py", "the notes (``/" + "work/shared/paper/x.txt``)"),
    (DOC, "run it in /" + "tmp/crmsim"),
    (DOC, "cache in /" + "home/me/.numba"),
    (DOC, "C:\\" + "Users\\me\\crmsim"),
    (DOC, "open fi" + "le:///srv/x.html"),
    ("README.md", "frames: see " + "DES" + "IGN" + ".md"),
    ("README.md", "[the notes](docs/" + "missing" + ".md)"),
    ("README.md", "[a config](config/" + "missing.yaml)"),
    ("src/crmsim/plan.py", '"""Study -> run table (' + "DES" + 'IGN section 5)."""'),
    ("src/crmsim/results.py", "see " + "CONVEN" + "TIONS, Parquet"),
    ("src/crmsim/platform.py", "# as the " + "br" + "ief says (" + "err" + "ata section 10)"),
    ("tests/test_theory.py", "# " + "Err" + "ata §8: the roll drift"),
])
def test_each_rule_fires_on_a_bad_line(tree, path, line):
    assert findings(path, line, tree), line


@pytest.mark.parametrize("path, line", [
    (".ci/run", "#!/usr/bin/env bash"),
    (".ci/run", 'cd "$(dirname "$0")/.."'),
    (DOC, "the controller reads /etc/slurm/slurm.conf; output goes to /dev/null"),
    (DOC, "see https://example.org/home/user/" + "tmp/page" + ".md and https://doi.org/10.3390/s22124583"),
    ("workflow/rules/analysis.smk", 'script: "' + ".." + '/scripts/stats.py"'),
    ("workflow/envs/crmsim.yaml", "      - -e .." + "/.."),
    (DOC, "[the README](../README.md) and [a section](physics.md#2-frames) and [top](#top)"),
    (DOC, "[mail](mailto:someone@example.org) and [web](https://snakemake.github.io)"),
    ("README.md", "runs/.../block~B.parquet, src/crmsim/data/imu, m/s and docs/corrections.md §8"),
    ("tests/errata_oracles.py", "def errata_table7(omega_r1, K): the errata_ transcriptions of docs/corrections.md §7"),
    ("pyproject.toml", 'readme = "README.md"'),
    ("tests/test_hostile.py", '("study-name-path", {"' + ".." + '/x": {}})'),
    ("tests/test_hostile.py", '["batch", "--out", "/' + 'tmp/x"],  # ' + "repository-check: " + "allow"),
])
def test_no_rule_fires_on_a_false_positive(tree, path, line):
    assert findings(path, line, tree) == []


# ----------------------------------------------------------------------------- the tracked tree


def test_no_tracked_file_refers_outside_the_repository(entries, tree):
    bad = []
    for mode, path in entries:
        if mode == "120000":
            continue                            # symbolic links: test_symlinks_stay_inside_the_repository
        text = _text(path)
        if text is not None:
            bad += findings(path, text, tree)
    assert not bad, "\n".join(bad)


def test_symlinks_stay_inside_the_repository(entries, tree):
    bad = []
    for mode, path in entries:
        if mode != "120000":
            continue
        target = os.readlink(ROOT / path)
        if os.path.isabs(target) or not tree.exists(posixpath.join(posixpath.dirname(path), target)):
            bad.append(f"{path} -> {target}")
    assert not bad, bad


def test_the_readme_stays_a_users_readme(tree):
    """At most ~150 lines, the two quick-start commands, and a link to every page in docs/."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 150
    assert "make study" in text and "make test" in text
    pages = sorted(posixpath.basename(f) for f in tree.files if posixpath.dirname(f) == "docs" and f.endswith(".md"))
    missing = [p for p in pages if f"(docs/{p})" not in text]
    assert not missing, f"README does not link {missing}"
