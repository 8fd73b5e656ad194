"""The numbers in the project's documents, generated from ``forcecontrol reproduce --json``.

The README's scenario table and the "claims as measured" block of each
``docs/scenarios/<name>.md`` are written between markers from a reproduce run, so that no
quoted number can go stale: a test regenerates both from a fresh run and compares.

    forcecontrol reproduce --json > reproduce.json
    python -m forcecontrol.docs reproduce.json        # rewrites README.md and docs/scenarios/*.md

A block is delimited by ``<!-- generated: KEY -->`` and ``<!-- end generated: KEY -->``.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path
from typing import Any, Mapping, Sequence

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


def update(report: Mapping[str, Any], root: Path) -> list[Path]:
    """Rewrite the generated blocks of ``root``/README.md and ``root``/docs/scenarios/*.md
    from a reproduce report. Returns the files written."""
    written = []
    readme = root / "README.md"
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
    return written


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) not in (1, 2):
        print("usage: python -m forcecontrol.docs REPRODUCE.json [PROJECT_ROOT]", file=sys.stderr)
        return 2
    report = json.loads(Path(args[0]).read_text(encoding="utf-8"))
    for path in update(report, Path(args[1] if len(args) > 1 else ".")):
        print(path)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
