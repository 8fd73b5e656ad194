"""The numbers in the project's documents, generated from ``forcecontrol reproduce --json`` or
checked against it, so that no quoted number can go stale.

Four mechanisms, each with its test:

generated blocks
    The README's scenario table and the "claims as measured" block of each
    ``docs/scenarios/<name>.md``, written between ``<!-- generated: KEY -->`` and
    ``<!-- end generated: KEY -->`` from a reproduce report (tests/test_reproduce.py compares
    them with a fresh run).
marked numbers
    A measured number in prose that is (a part of) a claim's value carries an invisible marker
    right after it (and its unit): ``0.216 s<!-- measured: park-khatib-static / with an exact
    model and R_k / link -->``, i.e. ``SCENARIO / CLAIM (name or unique prefix) / KEY / KEY ...``
    (:func:`resolve`; ``* 100`` scales, ``\\|`` escapes a pipe inside a table cell). The
    rewrite writes each from the report to the digits written (:func:`format_like`);
    tests/test_reproduce.py fails naming the page, line and marker of every stale number and
    of every marker that names nothing (:func:`stale_measured`).
quoted thresholds
    ``| `NAME` | value |`` rows and ``` `NAME = value` ``` / ``` `NAME` = value ``` in the
    scenario pages are checked against the constant of the scenario's claims module (or
    class) by tests/test_docs.py (:func:`stale_thresholds`), units and percentages read.
studies
    Measured numbers of other runs (variants, sweeps, linear models) are registered studies,
    ``STUDIES`` (name → function returning markdown) of ``scenarios/<paper>/studies.py``,
    written into ``<!-- generated: study:NAME -->`` blocks; tests/test_docs.py checks that
    every block has its study and every study its block, and reruns the cheap ones.

    forcecontrol reproduce --json > reproduce.json
    python -m forcecontrol.docs reproduce.json        # generated blocks and marked numbers
    python -m forcecontrol.docs --studies [NAME ...]  # the study blocks (runs the studies)
"""

from __future__ import annotations

import json
import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from ._io import to_json
from .claims import summary_text

README_KEY = "scenarios"
CLAIMS_KEY = "claims"


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def readme_table(report: Mapping[str, Any], classes: Mapping[str, Any] | None = None) -> str:
    """The README's scenario table (markdown) from a reproduce report: name, what it shows,
    its claims by status, source; then the documented deviations with their reasons."""
    if classes is None:
        from .scenarios.base import scenario_classes

        classes = scenario_classes()
    lines = ["| name | what | claims | source |", "| --- | --- | --- | --- |"]
    deviations: list[str] = []
    for sc in report["scenarios"]:
        cls = classes[sc["scenario"]]
        counts = {"reproduced": 0, "deviates": 0, "fails": 0}
        for c in sc["claims"]:
            counts[c["status"]] += 1
            if c["status"] == "deviates":
                where = f" ({c['evidence']})" if c.get("evidence") else ""
                deviations.append(f"- `{sc['scenario']}`: {_cell(c['name'])}. {_cell(c['reason'])}{where}")
        lines.append(f"| `{sc['scenario']}` | {_cell(cls.summary)} | {_short(counts)} | {_cell(cls.source)} |")
    total = {"reproduced": 0, "deviates": 0, "fails": 0}
    for sc in report["scenarios"]:
        for c in sc["claims"]:
            total[c["status"]] += 1
    lines += ["", f"In all: {summary_text(total)}."]
    if deviations:
        lines += ["", "Documented deviations from the papers (the paper's statement, what we measure, why):", ""]
        lines += deviations
    return "\n".join(lines)


def _short(counts: Mapping[str, int]) -> str:
    """"3 reproduced, 1 deviates", naming only the statuses present."""
    words = {"reproduced": "reproduced", "deviates": "deviate" if counts.get("deviates", 0) > 1 else "deviates",
             "fails": "fail" if counts.get("fails", 0) > 1 else "fails"}
    parts = [f"{counts[k]} {words[k]}" for k in ("reproduced", "deviates", "fails") if counts.get(k)]
    return ", ".join(parts) or "none"


def claims_block(scenario: Mapping[str, Any]) -> str:
    """A scenario page's "claims as measured" block: one entry per claim with its status,
    the measured value, the test and the source."""
    lines = [f"Measured by `forcecontrol reproduce` with the scenario's defaults: "
             f"{summary_text(_counts(scenario['claims']))}.", ""]
    for c in scenario["claims"]:
        lines.append(f"- **{c['status']}**: {c['name']} (expected {c['expected']}; {c['source']})")
        lines.append(f"  - measured: `{to_json(c['value'])}`")
        if c.get("reason"):
            lines.append(f"  - deviation: {c['reason']}" + (f" (evidence: {c['evidence']})" if c.get("evidence") else ""))
    return "\n".join(lines)


def _counts(claims: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    counts = {"reproduced": 0, "deviates": 0, "fails": 0}
    for c in claims:
        counts[c["status"]] += 1
    return counts


def _markers(key: str) -> tuple[str, str]:
    return f"<!-- generated: {key} -->", f"<!-- end generated: {key} -->"


def generated_block(text: str, key: str) -> str | None:
    """The text between the markers of ``key`` (stripped), or None without markers."""
    begin, end = _markers(key)
    m = re.search(re.escape(begin) + r"\n(.*?)\n?" + re.escape(end), text, flags=re.S)
    return None if m is None else m.group(1).strip()


def replace_block(text: str, key: str, block: str, heading: str | None = None) -> str:
    """``text`` with the block of ``key`` replaced by ``block``; appended (under ``heading``)
    when the markers are missing."""
    begin, end = _markers(key)
    new = f"{begin}\n{block.strip()}\n{end}"
    pattern = re.escape(begin) + r".*?" + re.escape(end)
    if re.search(pattern, text, flags=re.S):
        return re.sub(pattern, lambda _: new, text, count=1, flags=re.S)
    head = f"\n## {heading}\n\n" if heading else "\n"
    return text.rstrip("\n") + "\n" + head + new + "\n"


# --------------------------------------------------------------------------------------------
# Numbers in prose: a measured number followed by an invisible marker naming the claim value
# it quotes, e.g. ``0.216 s<!-- measured: park-khatib-static / with an exact model and R_k / link -->``.

MEASURED_PATTERN = re.compile(
    r"(?<![\w.])(?P<num>[−-]?(?:\d{1,3}(?:[\u2009\u00a0 ]\d{3})+|\d+)(?:\.\d+)?(?:e[−-]?\d+)?)"
    r"(?P<unit>(?:[ \u00a0\u2009]?[^\s\d<|(),;]{1,8}){0,3})"
    r"<!-- measured: (?P<ref>[^>]*?) -->")


class MarkerError(LookupError):
    """A marker that names no scenario, claim or key of the report."""


@dataclass(frozen=True)
class Mark:
    """One marked number: where it is (1-based line), what is written, what it refers to."""

    line: int
    written: str
    ref: str
    start: int
    end: int


def measured_marks(text: str) -> list[Mark]:
    """Every marked number of a page, in order."""
    return [Mark(text.count("\n", 0, m.start()) + 1, m.group("num"), m.group("ref").strip(),
                 m.start("num"), m.end("num")) for m in MEASURED_PATTERN.finditer(text)]


def unmarked_references(text: str) -> list[int]:
    """Lines holding a ``<!-- measured: ... -->`` marker with no number right before it (a
    marker quoted in backticks is text, not a marker)."""
    found = {m.start() + m.group(0).index("<!--") for m in MEASURED_PATTERN.finditer(text)}
    return [text.count("\n", 0, i) + 1 for i in (m.start() for m in re.finditer(r"(?<!`)<!-- measured:", text))
            if i not in found]


def _pick(options: Sequence[str], key: str, what: str) -> str:
    if key in options:
        return key
    hits = [o for o in options if o.startswith(key)]
    if len(hits) != 1:
        raise MarkerError(f"{what} {key!r}: " + ("matches " + ", ".join(map(repr, hits)) if hits else
                                                 "not one of " + ", ".join(map(repr, options))))
    return hits[0]


def resolve(report: Mapping[str, Any], ref: str) -> float:
    """The number a marker names: ``SCENARIO / CLAIM / KEY / KEY ...`` (the claim by its name
    or a unique prefix of it, each key a key of a dict (exact or a unique prefix) or an index of
    a list), optionally ending in ``* FACTOR`` (e.g. ``* 100`` for a percentage). A dict
    reached at the end stands for its ``measured`` entry. ``\\|`` stands for ``|`` (a marker in
    a table cell escapes its pipes)."""
    ref = ref.replace("\\|", "|")  # a marker inside a markdown table cell escapes its pipes
    factor = 1.0
    if "*" in ref:
        ref, _, f = ref.rpartition("*")
        factor = float(f)
    parts = [p.strip() for p in ref.split(" / ")]
    if len(parts) < 2:
        raise MarkerError(f"{ref!r}: expected SCENARIO / CLAIM [/ KEY ...]")
    scenarios = {s["scenario"]: s for s in report["scenarios"]}
    name = parts[0]
    if name not in scenarios:
        raise MarkerError(f"scenario {name!r}: not in the report")
    claims = {c["name"]: c for c in scenarios[name]["claims"]}
    value: Any = claims[_pick(list(claims), parts[1], f"{name}: claim")]["value"]
    for key in parts[2:]:
        if isinstance(value, Mapping):
            value = value[_pick([str(k) for k in value], key, f"{name} / {parts[1]}: key")]
        elif isinstance(value, list) and re.fullmatch(r"-?\d+", key) and -len(value) <= int(key) < len(value):
            value = value[int(key)]
        else:
            raise MarkerError(f"{ref}: key {key!r} into {type(value).__name__} {to_json(value)[:80]}")
    if isinstance(value, Mapping) and "measured" in value:
        value = value["measured"]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MarkerError(f"{ref}: names {to_json(value)[:80]}, not a number")
    return float(value) * factor


def format_like(value: float, written: str) -> str:
    """``value`` written as ``written`` is: the same number of decimals (of the mantissa, for
    ``9e-12``), the same minus sign and thousands separator."""
    if "e" in written:  # scientific: the same digits of the mantissa, the exponent as written
        mantissa = written.split("e")[0]
        digits = len(mantissa.split(".")[1]) if "." in mantissa else 0
        m, _, exp = f"{value:.{digits}e}".partition("e")
        text = f"{m}e{int(exp)}"
        return text.replace("-", "−") if "−" in written else text
    decimals = len(written.split(".")[1]) if "." in written else 0
    sep = next((c for c in "\u2009\u00a0 " if c in written), None)
    text = f"{abs(value):,.{decimals}f}" if sep else f"{abs(value):.{decimals}f}"
    if sep:
        text = text.replace(",", sep)
    if value < 0 and float(text.replace(sep or ",", "")) != 0.0:
        text = ("−" if "−" in written else "-") + text
    return text


def rewrite_measured(text: str, report: Mapping[str, Any]) -> str:
    """``text`` with every marked number rewritten from the report, to the digits written. A
    marker naming a scenario the report does not hold (a report of some scenarios only) is
    left as it is."""
    ran = {sc["scenario"] for sc in report["scenarios"]}
    out, last = [], 0
    for mark in measured_marks(text):
        if _marker_scenario(mark.ref) not in ran:
            continue
        out += [text[last:mark.start], format_like(resolve(report, mark.ref), mark.written)]
        last = mark.end
    return "".join(out) + text[last:]


def _marker_scenario(ref: str) -> str:
    """The scenario a marker's reference names (its first part)."""
    return ref.split(" / ", 1)[0].strip()


def stale_measured(text: str, report: Mapping[str, Any], page: str = "page") -> list[str]:
    """One message per marked number that differs from the report (to the digits written) or
    whose marker names nothing in it, and per marker with no number before it."""
    problems = [f"{page}:{line}: a measured marker with no number right before it"
                for line in unmarked_references(text)]
    for mark in measured_marks(text):
        try:
            fresh = format_like(resolve(report, mark.ref), mark.written)
        except (MarkerError, ValueError) as e:
            problems.append(f"{page}:{mark.line}: <!-- measured: {mark.ref} -->: {e}")
            continue
        if fresh != mark.written:
            problems.append(f"{page}:{mark.line}: {mark.written} is stale, the run gives {fresh} "
                            f"(<!-- measured: {mark.ref} -->)")
    return problems


def document_pages(root: Path) -> list[Path]:
    """The pages whose numbers are generated or checked: README.md and docs/**/*.md."""
    return [root / "README.md", *sorted((root / "docs").rglob("*.md"))]


# --------------------------------------------------------------------------------------------
# Thresholds quoted on the pages: ``| `NAME` | value ... |`` table rows, ``` `NAME = value` ``` and
# ``` `NAME` = value ``` in prose, each checked against the constant of the page's claims module (or scenario class).

_THRESHOLD_ROW = re.compile(r"^\|\s*`(?P<name>\w+)`[^|]*\|\s*(?P<value>[^|]+?)\s*\|", re.M)
_THRESHOLD_INLINE = re.compile(r"`(?P<name>[A-Z][A-Z0-9_]+) = (?P<value>[^`]+)`"
                               r"|`(?P<name2>[A-Z][A-Z0-9_]+)` = (?P<value2>[^|;(`]+?)\s*(?=[|;(]|$)", re.M)
_UNITS = {"%": 0.01, "ms": 1e-3, "mm": 1e-3, "mrad": 1e-3, "cm": 1e-2, "µm": 1e-6, "μm": 1e-6, "kN/m": 1e3}


def threshold_quotes(text: str) -> list[tuple[int, str, str]]:
    """(line, constant, quoted value) of every threshold the page quotes."""
    found = [(m.start(), m.group("name") or m.group("name2"), m.group("value") or m.group("value2"))
             for p in (_THRESHOLD_ROW, _THRESHOLD_INLINE) for m in p.finditer(text)]
    return [(text.count("\n", 0, i) + 1, n, v) for i, n, v in sorted(found)]


def quoted_value(text: str, lookup: Any) -> float:
    """A quoted threshold as a number: ``10 %`` → 0.1, ``50 ms`` → 0.05, ``0.5 s`` → 0.5,
    ``2 × NAME`` → 2 × the constant NAME; words after the number and unit are commentary."""
    m = re.match(r"\s*(?P<num>[−-]?\d[\d\u2009 ]*(?:\.\d+)?(?:e[−-]?\d+)?)\s*(?P<rest>.*)", text)
    if m is None:
        raise ValueError(f"{text!r}: no number")
    value = float(m.group("num").replace("\u2009", "").replace(" ", "").replace("−", "-"))
    rest = m.group("rest")
    times = re.match(r"[×x*]\s*`?(\w+)`?", rest)
    if times:
        return value * float(lookup(times.group(1)))
    unit = rest.split(" ")[0].rstrip(",;.") if rest else ""
    return value * _UNITS.get(unit, 1.0)


def threshold_modules(name: str) -> list[Any]:
    """Where a scenario page's constants live: its package's claims module, then the
    scenario's class (class constants)."""
    import importlib

    from .scenarios.base import scenario_classes

    cls = scenario_classes()[name]
    module = cls.__module__
    package = module.rpartition(".")[0]
    places: list[Any] = []
    for candidate in (f"{package}.claims", module):
        try:
            places.append(importlib.import_module(candidate))
        except ImportError:
            pass
    return places + [cls]


def stale_thresholds(root: Path) -> list[str]:
    """One message per threshold a docs/scenarios page quotes that its code does not hold."""
    from .scenarios.base import scenario_names

    problems = []
    for name in scenario_names():
        page = root / "docs" / "scenarios" / f"{name}.md"
        if not page.is_file():
            continue
        places = threshold_modules(name)

        def lookup(const: str, places: list[Any] = places, name: str = name) -> Any:
            for p in places:
                if hasattr(p, const):
                    return getattr(p, const)
            raise MarkerError(f"{name}: no constant {const} in " + ", ".join(getattr(p, "__name__", str(p))
                                                                            for p in places))

        for line, const, quoted in threshold_quotes(page.read_text(encoding="utf-8")):
            where = f"{page.relative_to(root)}:{line}: `{const}`"
            try:
                actual = lookup(const)
                value = quoted_value(quoted, lookup)
            except (MarkerError, ValueError) as e:
                problems.append(f"{where}: {e}")
                continue
            actual = tuple(actual) if isinstance(actual, (tuple, list)) else (actual,)
            if not any(isinstance(a, (int, float)) and math.isclose(value, float(a), rel_tol=1e-9, abs_tol=1e-15)
                       for a in actual):
                problems.append(f"{where}: quoted {quoted!r} = {value:g}, the code holds {actual}")
    return problems


# --------------------------------------------------------------------------------------------
# Studies: measured numbers of runs other than the claims' (variants, sweeps, linear models),
# each a registered function of a paper package's ``studies`` module (``STUDIES``, name →
# function returning markdown), written into ``<!-- generated: study:NAME -->`` blocks.

STUDY_PREFIX = "study:"


def study_registry() -> dict[str, Callable[[], str]]:
    """Every registered study, from ``forcecontrol.scenarios.<paper>.studies.STUDIES``."""
    import importlib
    import pkgutil

    from . import scenarios

    registry: dict[str, Callable[[], str]] = {}
    for info in pkgutil.iter_modules(scenarios.__path__):
        if not info.ispkg:
            continue
        try:
            module = importlib.import_module(f"{scenarios.__name__}.{info.name}.studies")
        except ModuleNotFoundError as e:
            if e.name and e.name.endswith(".studies"):
                continue
            raise
        for key, fn in module.STUDIES.items():
            if key in registry:
                raise ValueError(f"study {key!r} registered twice")
            registry[key] = fn
    return registry


def study_blocks(text: str) -> list[str]:
    """The names of the study blocks on a page (a begin and its end marker), in order."""
    prefix = re.escape(STUDY_PREFIX)
    return re.findall(r"<!-- generated: " + prefix + r"([\w.-]+) -->.*?<!-- end generated: " + prefix + r"\1 -->",
                      text, flags=re.S)


def update_studies(root: Path, names: Sequence[str] | None = None) -> list[Path]:
    """Run the studies (all, or ``names``) and rewrite their blocks on the pages."""
    registry = study_registry()
    wanted = list(registry) if not names else list(names)
    unknown = [n for n in wanted if n not in registry]
    if unknown:
        raise MarkerError(f"no study {unknown}: registered are {sorted(registry)}")
    cache: dict[str, str] = {}
    written = []
    for page in document_pages(root):
        if not page.is_file():
            continue
        text = page.read_text(encoding="utf-8")
        new = text
        for key in study_blocks(text):
            if key in wanted:
                if key not in cache:
                    cache[key] = registry[key]()
                new = replace_block(new, STUDY_PREFIX + key, cache[key])
        if new != text:
            page.write_text(new, encoding="utf-8")
            written.append(page)
    return written


def update(report: Mapping[str, Any], root: Path) -> list[Path]:
    """Rewrite, from a reproduce report, the generated blocks of ``root``/README.md and
    ``root``/docs/scenarios/*.md and every marked number of the documents (README.md,
    docs/**/*.md). Returns the files written.

    A report of some scenarios only (``reproduce NAME ...``) rewrites their pages' blocks and
    the numbers marked from them, and leaves the README's table of every scenario as it is
    (rebuilt from these alone, it would lose every other row)."""
    from .scenarios.base import scenario_names

    written = []
    readme = root / "README.md"
    if set(scenario_names()) <= {sc["scenario"] for sc in report["scenarios"]}:
        readme.write_text(replace_block(readme.read_text(encoding="utf-8"), README_KEY, readme_table(report)),
                          encoding="utf-8")
        written.append(readme)
    pages = root / "docs" / "scenarios"
    pages.mkdir(parents=True, exist_ok=True)
    for sc in report["scenarios"]:
        page = pages / f"{sc['scenario']}.md"
        text = page.read_text(encoding="utf-8") if page.exists() else f"# {sc['scenario']}\n"
        page.write_text(replace_block(text, CLAIMS_KEY, claims_block(sc), heading="Claims as measured"),
                        encoding="utf-8")
        written.append(page)
    for page in document_pages(root):
        if page.is_file():
            text = page.read_text(encoding="utf-8")
            new = rewrite_measured(text, report)
            if new != text:
                page.write_text(new, encoding="utf-8")
                if page not in written:
                    written.append(page)
    return written


USAGE = """usage: python -m forcecontrol.docs REPRODUCE.json [PROJECT_ROOT]
       python -m forcecontrol.docs --studies [NAME ...] [--root PROJECT_ROOT]"""


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if args[:1] == ["--studies"]:
        rest = args[1:]
        root = Path(".")
        if "--root" in rest:
            i = rest.index("--root")
            if i + 1 >= len(rest):
                print(USAGE, file=sys.stderr)
                return 2
            root = Path(rest[i + 1])
            rest = rest[:i] + rest[i + 2:]
        try:
            paths = update_studies(root, rest or None)
        except MarkerError as e:
            print(e, file=sys.stderr)
            return 2
        for path in paths:
            print(path)
        return 0
    if len(args) not in (1, 2) or args[0].startswith("-"):
        print(USAGE, file=sys.stderr)
        return 2
    report = json.loads(Path(args[0]).read_text(encoding="utf-8"))
    try:
        paths = update(report, Path(args[1] if len(args) > 1 else "."))
    except MarkerError as e:
        print(e, file=sys.stderr)
        return 2
    for path in paths:
        print(path)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
