"""Artifacts of runs on disk, and the one-page HTML report of many scenarios.

Nothing is ever overwritten: a run directory that exists already gets a numbered sibling.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Iterable

from .claims import summarise, summary_text
from .scenarios.base import Run
from ._io import open_new, to_json
from .analysis.plots import save_figure


def fresh_dir(base: str | Path) -> Path:
    """``base`` if it does not exist, else ``base-2``, ``base-3``, …; created empty."""
    base = Path(base)
    candidate, k = base, 1
    while candidate.exists():
        k += 1
        candidate = base.with_name(f"{base.name}-{k}")
    candidate.mkdir(parents=True)
    return candidate


def write_run(run: Run, directory: Path) -> dict[str, str]:
    """Write a run's data, figure and summary into ``directory`` (which must be new or
    empty of these names). Returns artifact name → path."""
    result = run.result
    paths = {
        "npz": result.to_npz(directory / "result.npz"),
        "csv": result.to_csv(directory / "result.csv"),
        "figure": directory / "figure.png",
        "summary": directory / "summary.json",
    }
    try:
        paths["parquet"] = result.to_parquet(directory / "result.parquet")
    except ImportError:  # pragma: no cover - pyarrow is optional
        pass
    except Exception as exc:  # optional format: a missing extra must not lose the other files
        if "pyarrow" not in str(exc):
            raise
    result.plot(paths["figure"])
    for name, fig in run.scenario.figures(result, run.companions).items():
        paths[f"figure:{name}"] = directory / f"{name}.png"
        save_figure(fig, paths[f"figure:{name}"])
    artifacts = {k: str(v) for k, v in paths.items()}
    summary = run.as_dict(artifacts)
    summary["metadata"] = result.metadata
    with open_new(paths["summary"]) as fh:
        fh.write(to_json(summary, indent=2))
    return artifacts


def write_report(runs: Iterable[tuple[Run, dict[str, str]]], path: Path, title: str = "forcecontrol report") -> Path:
    """One HTML page: per scenario its figure (embedded), claims table and metrics."""
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>{html.escape(title)}</title>",
        "<style>body{font-family:sans-serif;max-width:1000px;margin:2em auto;color:#222}"
        "table{border-collapse:collapse;margin:.5em 0 1.5em}td,th{border:1px solid #ccc;padding:.3em .6em;"
        "text-align:left;vertical-align:top;font-size:90%}.ok{color:#070}.fail{color:#b00;font-weight:bold}"
        ".dev{color:#a60}.over{color:#555;font-style:italic}img{max-width:100%}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
    ]
    runs = list(runs)
    counts = summarise(c for r, _ in runs for c in r.claims)
    parts.append(f"<p>{summary_text(counts)}, across {len(runs)} scenarios.</p>")
    parts.append("<table><tr><th>scenario</th><th>claims</th></tr>")
    for run, _ in runs:
        ok = run.passed
        over = " <span class='over'>(overridden)</span>" if run.overrides else ""
        parts.append(
            f"<tr><td><a href='#{html.escape(run.scenario.name)}'>{html.escape(run.scenario.name)}</a>{over}</td>"
            f"<td class='{'ok' if ok else 'fail'}'>{html.escape(summary_text(run.counts))}</td></tr>"
        )
    parts.append("</table>")
    for run, artifacts in runs:
        sc = run.scenario
        parts.append(f"<h2 id='{html.escape(sc.name)}'>{html.escape(sc.name)}</h2>")
        parts.append(f"<p>{html.escape(sc.summary)}<br><small>source: {html.escape(sc.source)}</small></p>")
        for key in ["figure"] + sorted(k for k in artifacts if k.startswith("figure:")):
            fig = artifacts.get(key)
            if fig and Path(fig).is_file():
                data = base64.b64encode(Path(fig).read_bytes()).decode()
                parts.append(f"<img alt='{html.escape(sc.name)} {html.escape(key)}' src='data:image/png;base64,{data}'>")
        if run.overrides:
            parts.append("<p class='over'>overridden fields (the claims are not measured on the scenario's own "
                         f"condition): <code>{html.escape(to_json(run.overrides))}</code></p>")
        parts.append("<table><tr><th>claim</th><th>status</th><th>measured</th><th>expected</th><th>source</th></tr>")
        for c in run.claims:
            cls = {"reproduced": "ok", "deviates": "dev"}.get(c.status, "fail")
            reason = ""
            if c.reason:
                evidence = f" (evidence: {html.escape(c.evidence)})" if c.evidence else ""
                reason = f"<br><small>deviation: {html.escape(c.reason)}{evidence}</small>"
            parts.append(
                f"<tr><td>{html.escape(c.name)}{reason}</td><td class='{cls}'>{html.escape(c.status)}"
                f"{' (overridden)' if c.overridden else ''}</td>"
                f"<td><code>{html.escape(to_json(c.value))}</code></td><td>{html.escape(c.expected)}</td>"
                f"<td>{html.escape(c.source)}</td></tr>"
            )
        parts.append("</table><table><tr><th>metric</th><th>value</th></tr>")
        for k, v in run.result.metrics().items():
            parts.append(f"<tr><td>{html.escape(k)}</td><td>{html.escape(to_json(v))}</td></tr>")
        parts.append("</table>")
    parts.append("</body></html>")
    with open_new(path) as fh:
        fh.write("\n".join(parts))
    return path
