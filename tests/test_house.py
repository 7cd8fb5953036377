"""The house rules of the tree's text (code, comments, docs, tests):

* **No history in the product.** Docs describe what is; tests assert what must hold, with a
  reason, not an old number. Commit hashes, "issue N", "Round N", "before:" figures, BEFORE
  dicts and "## History" sections belong to git history (and CHANGELOG.md), not to docs/,
  tests/, the sources or the README.
* **Honest references.** Every `docs/X.md "Heading"`, `README "Heading"` and `§ "Heading"`
  reference in code and docs names a heading that exists in that file; every `docs/X.md §N`
  names a numbered section that exists.
* **The tests table lists every test module.**
"""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: where the product's text lives (CHANGELOG.md, the one place for history, is not scanned)
SCANNED = ("README.md", "docs", "tests", "csrc", "codegen", "quadmpc", "quadmpc_tools",
           "firmware_sim", "firmware")
TEXT_SUFFIXES = {".py", ".c", ".h", ".md", ".txt", ".mk", ".cmake", ".in", ".ld", ".sh", ".toml",
                 ".cfg", ".json", ".yml", ".yaml", ""}


def tracked_files() -> list[Path]:
    out = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard",
                          "--", *SCANNED], cwd=ROOT,
                         capture_output=True, text=True)
    if out.returncode != 0:                          # not a git checkout: walk the folders
        files = [p for d in SCANNED for p in ([ROOT / d] if (ROOT / d).is_file()
                                              else (ROOT / d).rglob("*")) if p.is_file()]
    else:
        files = [ROOT / f for f in out.stdout.split("\0") if f]
    return [p for p in files if p.suffix in TEXT_SUFFIXES and p.is_file()
            and "__pycache__" not in p.parts]


def lines_of(path: Path):
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        return
    yield from enumerate(text.splitlines(), 1)


def rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


# ======================================================================== history
#: Words that mark history. "before (memcmp)" and the like are not history; "before (817823c)"
#: is, and so is "before:" (a before-figure) and a BEFORE / ISSUE_BEFORE table.
HISTORY_WORDS = re.compile(
    r"\b[Ii]ssue \d+|\b[Ii]ssue #\d+|\b[Rr]ound \d+\b|\bbefore:|\bISSUE_BEFORE\b|\bBEFORE\b"
    r"|^\s*#+\s*History\b|\bbefore \((?:commit )?[0-9a-f]{7,40}\)|\(issue:|\b[Tt]he issue's\b"
    r"|\b[Tt]he issue asks?\b")
#: A git commit hash as people quote it: 7 (git's short form) to 12 hex digits, or all 40,
#: with letters and digits both. 8-digit words are left alone: they are the 32-bit words of
#: the SIL records and float bit patterns (3f800000); "0x..." literals are constants.
HASH = re.compile(r"(?<![0-9A-Za-z_.\-/])(?:[0-9a-f]{7}|[0-9a-f]{9,12}|[0-9a-f]{40})"
                  r"(?![0-9A-Za-z_])")
#: Files that may carry hashes: tables the tools write, stamped with the commit and the drop's
#: content hash they were measured at, and the drop itself.
HASH_ALLOWED = ("docs/measured/", "generated/")
#: A line that names a content hash (of the drop or of inputs) is data, not history.
CONTENT_HASH = re.compile(r"content[ _]hash|sha256|QMPC_CONTENT_HASH", re.I)
#: (file, text of the line) pairs the rules cannot tell from history. Every entry says why.
ALLOWED = {
    # C sources of the harnesses, left as they are while the C is owned elsewhere: "as before:"
    # is the input format's older layout, not a figure
    ("tests/fuzz/fuzz_flight.c", "zeros = unprepared as before:"),
    # the DAQP benchmark harness's reason for its tolerance (C, owned with the harnesses)
    ("firmware/bench/bench_daqp.c", "(issue 13)"),
}


def is_hash(token: str) -> bool:
    return bool(re.search(r"[a-f]", token) and re.search(r"[0-9]", token))


def history_markers(path: Path, name: str | None = None) -> list[str]:
    name = name or rel(path)
    hashes_ok = name.startswith(HASH_ALLOWED)
    found = []
    for no, line in lines_of(path):
        if any(name == f and text in line for f, text in ALLOWED):
            continue
        hits = [m.group() for m in HISTORY_WORDS.finditer(line)]
        if not hashes_ok and not CONTENT_HASH.search(line):
            hits += [m.group() for m in HASH.finditer(line) if is_hash(m.group())
                     and line[max(0, m.start() - 2):m.start()] != "0x"]
        if hits:
            found.append(f"{name}:{no}: {hits}: {line.strip()[:100]}")
    return found


def test_no_history_in_the_product():
    files = tracked_files()
    assert len(files) > 200
    # this file names the markers it looks for (its patterns and probes)
    found = [hit for p in files if p != Path(__file__).resolve() for hit in history_markers(p)]
    assert not found, ("history in the product (move it to git history or CHANGELOG.md; a "
                       "test states the contract it protects):\n" + "\n".join(found))


def test_history_markers_are_seen(tmp_path):
    """The check finds each form it names, and leaves the look-alikes alone."""
    probe = tmp_path / "probe.md"
    text = ["figures of commit 817823c", "as issue 13 asked", "## Round 2: the CLI",
            "drops 2.28 µs (before: 19.3)", "BEFORE = {", "## History: old campaigns",
            "before (817823c) | now", "(issue: flight grade)", "the issue's cases",
            # look-alikes
            "byte-identical to before (memcmp)", "axis 00000000 00000003 3f800000",
            "0x7fc00000ab", "content hash `34902efc...`", "rounds to 1", "seed 20261216"]
    probe.write_text("\n".join(text) + "\n")
    hits = [int(h.split(":")[1]) for h in history_markers(probe, "docs/probe.md")]
    assert hits == list(range(1, 10)), hits


# ======================================================================== references
DOC_FILE = r"(?<![\w/])(?:docs/[\w\-]+\.md|README(?:\.md)?)"
#: docs/X.md "Heading" | docs/X.md, "Heading" | [docs/X.md](docs/X.md), "Heading" |
#: docs/X.md §3 "Heading" | README "Heading"
NAMED = re.compile(r"`?(?P<file>" + DOC_FILE + r")`?(?:\]\([^)]*\))?,?\s*(?:§\s?[\d.]+\s*)?"
                   r"[\"“](?P<head>\w[^\"”\n]{1,79})[\"”]")
#: docs/X.md §3 | docs/X.md §6.3 (a numbered section)
NUMBERED = re.compile(r"`?(?P<file>(?<![\w/])docs/[\w\-]+\.md)`?(?:\]\([^)]*\))?,?\s*§\s?"
                      r"(?P<num>\d+(?:\.\d+)?)")
#: inside a doc: § "Heading" | see "Heading" (a section of the same file)
SAME_FILE = re.compile(r"(?:§\s?|[Ss]ee )[\"“](?P<head>\w[^\"”\n]{1,79})[\"”]")
#: inside a doc: §3, §6.3 (same file), unless a file name comes right before it
SAME_FILE_NUM = re.compile(r"(?<![\w.)\]`])\s§\s?(?P<num>\d+(?:\.\d+)?)")


def headings(path: Path) -> list[str]:
    out, fence = [], False
    for _, line in lines_of(path):
        if line.startswith("```"):
            fence = not fence
        elif not fence and re.match(r"#{1,6} ", line):
            out.append(line.lstrip("#").strip())
    return out


def _norm(text: str) -> str:
    text = re.sub(r"[`*_]", "", text).strip().lower()
    text = re.sub(r"^\d+(\.\d+)*\.?\s+", "", text)          # "6.3 Noise" / "2. One step"
    return re.sub(r"^the\s+", "", text)


def heading_exists(path: Path, head: str) -> bool:
    """A reference names a heading by its text or by the text's beginning ("Targets" for
    "Targets against DAQP ..."), numbering, markup and a leading "The" aside."""
    want = _norm(head)
    return any(_norm(h).startswith(want) for h in headings(path))


def section_exists(path: Path, num: str) -> bool:
    return any(re.match(re.escape(num) + r"(\.|\s)", h) for h in headings(path))


def doc_path(name: str) -> Path:
    return ROOT / ("README.md" if name.startswith("README") else name)


def references() -> list[tuple[str, int, str, str, str]]:
    """(file, line, target doc, kind "heading" / "section", what) of every reference; matched
    on the whole text, so a reference may break across lines."""
    out = []
    for path in tracked_files():
        name = rel(path)
        if path == Path(__file__).resolve():         # its docs and probes show the forms
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        is_doc = path.suffix == ".md" and not name.startswith(("docs/measured/", "generated/"))

        def line(m) -> int:
            return text.count("\n", 0, m.start()) + 1

        named, numbered = list(NAMED.finditer(text)), list(NUMBERED.finditer(text))
        out += [(name, line(m), m["file"], "heading", m["head"]) for m in named]
        out += [(name, line(m), m["file"], "section", m["num"]) for m in numbered]
        if is_doc:                      # what another file's reference covers is not this one's
            inside = [range(m.start(), m.end()) for m in named + numbered]
            out += [(name, line(m), name, kind, m[group])
                    for pattern, kind, group in ((SAME_FILE, "heading", "head"),
                                                 (SAME_FILE_NUM, "section", "num"))
                    for m in pattern.finditer(text)
                    if not any(m.end() - 1 in r for r in inside)]
    return out


def test_every_named_heading_exists():
    refs = references()
    assert len(refs) > 40, len(refs)
    bad = []
    for name, no, target, kind, what in refs:
        doc = doc_path(target)
        ok = doc.is_file() and (heading_exists(doc, what) if kind == "heading"
                                else section_exists(doc, what))
        if not ok:
            bad.append(f"{name}:{no}: {target} {'§' + what if kind == 'section' else repr(what)}")
    assert not bad, "references to headings that do not exist:\n" + "\n".join(bad)


def test_reference_parser_sees_each_form():
    line = ('(docs/flight.md, "Yaw limits"), docs/guidance.md "Speed planning", '
            '[docs/guidance.md](docs/guidance.md), "Bounded polylines", README "Numerics", '
            'docs/firmware.md §3 "Instructions per call", docs/flight.md §6.3')
    named = [(m["file"], m["head"]) for m in NAMED.finditer(line)]
    assert named == [("docs/flight.md", "Yaw limits"), ("docs/guidance.md", "Speed planning"),
                     ("docs/guidance.md", "Bounded polylines"), ("README", "Numerics"),
                     ("docs/firmware.md", "Instructions per call")]
    assert [m["num"] for m in NUMBERED.finditer(line)] == ["3", "6.3"]
    assert heading_exists(ROOT / "docs" / "flight.md", "Carried state")      # "3. The carried"
    assert not heading_exists(ROOT / "docs" / "flight.md", "Thrust and body rates of nothing")


# ======================================================================== tests table
def listed_in_tests_tables() -> dict[str, set[str]]:
    """Markdown tables whose header is `| file | what it checks |`: doc -> the modules listed."""
    out = {}
    for path in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        listed, inside = set(), False
        for _, line in lines_of(path):
            if re.match(r"\|\s*file\s*\|\s*what it checks\s*\|", line):
                inside, out[rel(path)] = True, listed
            elif inside and line.startswith("|"):
                listed.update(re.findall(r"`(test_\w+\.py)`", line.split("|")[1]))
            else:
                inside = False
    return out


def test_the_tests_table_lists_every_test_module():
    tables = listed_in_tests_tables()
    assert tables, "no tests table (| file | what it checks |) in README.md or docs/"
    modules = {p.name for p in (ROOT / "tests").glob("test_*.py")}
    for doc, listed in tables.items():
        assert not modules - listed, f"{doc}'s tests table lacks {sorted(modules - listed)}"
        assert not listed - modules, f"{doc}'s tests table lists {sorted(listed - modules)}"
