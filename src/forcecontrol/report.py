"""Artifacts of runs on disk, and the one-page HTML report of many scenarios.

Nothing is ever overwritten: a run directory that exists already gets a numbered sibling.
Nothing is half-written: a run's directory is filled under a hidden temporary sibling and
renamed when complete, a report file is published whole (:mod:`forcecontrol._io`); Ctrl-C
while writing leaves no directory or file under the final name. A stopped run (a safety
stop or a divergence) is written too, with its data up to the event, and marked so in its
``summary.json`` (``"status"``, ``"stop"``) and in the report.
"""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

from ._format import MISSING, flatten, lookup, metric_text, metric_unit, value_text
from .claims import summarise, summary_text
from .scenarios.base import Run
from ._io import atomic_new, fresh_name, open_new, staged_dir, to_json
from .analysis.plots import drawn_at_png_dpi, save_figure


def fresh_dir(base: str | Path) -> Path:
    """``base`` if it does not exist, else ``base-2``, ``base-3``, …; created empty."""
    base = Path(base)
    candidate, k = base, 1
    while candidate.exists():
        k += 1
        candidate = base.with_name(f"{base.name}-{k}")
    candidate.mkdir(parents=True)
    return candidate


def run_status(run: Run) -> str:
    """The run's status: "complete", or the kind of the event that ended it ("safety-stop",
    "diverged")."""
    return "complete" if run.stop is None else str(run.stop.get("kind", "stopped"))


def stop_text(stop: dict) -> str:
    """One line: what ended a run, when and why."""
    where = f" in {stop['run']}" if stop.get("run") else ""
    return f"{stop.get('kind', 'stopped')}{where} at t = {float(stop.get('time', float('nan'))):.6g} s: {stop.get('cause', '')}"


def write_run(run: Run, directory: Path, report_title: str | None = None) -> dict[str, str]:
    """Write a run's data, figure and summary (and, given ``report_title``, its HTML report)
    as the directory ``directory``, which must not exist yet or be an empty directory
    reserved for it. Written atomically: into a hidden temporary sibling, renamed to
    ``directory`` when complete. Returns artifact name → path (under ``directory``)."""
    directory = Path(directory)
    with staged_dir(directory) as staging:
        return _write_run_files(run, staging, directory, report_title)


def write_new_run(run: Run, base: Path, report_title: str | None = None) -> tuple[Path, dict[str, str]]:
    """:func:`write_run` into ``base``, or its first free numbered sibling (``base-2``, …)."""
    directory = fresh_name(base)
    return directory, write_run(run, directory, report_title)


def _write_run_files(run: Run, staging: Path, final: Path, report_title: str | None) -> dict[str, str]:
    """The files of one run, written under ``staging``; the paths returned (and recorded in
    summary.json) name them where they will be, under ``final``."""
    result = run.result
    staging.mkdir(parents=True, exist_ok=True)
    names = {"npz": "result.npz", "csv": "result.csv", "figure": "figure.png", "summary": "summary.json"}
    result.to_npz(staging / names["npz"])
    result.to_csv(staging / names["csv"])
    try:
        result.to_parquet(staging / "result.parquet")
        names["parquet"] = "result.parquet"
    except ImportError:  # pragma: no cover - pyarrow is optional
        pass
    except Exception as exc:  # optional format: a missing extra must not lose the other files
        if "pyarrow" not in str(exc):
            raise
    names.update(_write_companions(run, staging))
    notes: dict[str, str] = {}
    with drawn_at_png_dpi():
        if run.stop is None:
            result.plot(staging / names["figure"])
            for name, fig in run.scenario.figures(result, run.companions).items():
                names[f"figure:{name}"] = f"{name}.png"
                save_figure(fig, staging / names[f"figure:{name}"])
        else:  # the data up to the event: the standard figure if it can be drawn, no scenario figures
            try:
                result.plot(staging / names["figure"])
            except Exception as exc:  # noqa: BLE001 - a truncated record may have nothing to plot
                del names["figure"]
                notes["figure"] = f"not drawn for the stopped run: {type(exc).__name__}: {exc}"
    artifacts = {k: str(final / v) for k, v in names.items()}
    if report_title is not None:
        artifacts["report"] = str(final / "report.html")
    summary = run.as_dict(artifacts)
    summary["status"] = run_status(run)
    if run.stop is not None:
        summary["note"] = ("the run ended early (" + stop_text(run.stop) + "); the data are those up to the event "
                           "and the claims were not evaluated")
    if notes:
        summary["notes"] = notes
    summary["metadata"] = result.metadata
    with open_new(staging / names["summary"]) as fh:
        fh.write(to_json(summary, indent=2))
    if report_title is not None:
        write_report([(run, artifacts)], staging / "report.html", report_title, locate=_locator(staging, final))
    return artifacts


def _write_companions(run: Run, staging: Path) -> dict[str, str]:
    """Each companion run's data as ``companions/<name>.npz`` (the arrays, units, labels and
    metadata of :meth:`Result.to_npz`), so that every claim's numbers can be recomputed
    from the files, not only the main run's: artifact key ``companion:<name>`` → its path
    under the run's directory. A companion that is the main run (or an earlier companion)
    itself is not written again: its key names that file."""
    out: dict[str, str] = {}
    written: dict[int, str] = {id(run.result): "result.npz"}
    used: set[str] = set()
    for name, result in run.companions.items():
        path = written.get(id(result))
        if path is None:
            stem = _file_stem(name)
            stem, k = stem, 2
            while stem in used:
                stem, k = f"{_file_stem(name)}-{k}", k + 1
            used.add(stem)
            path = written[id(result)] = f"companions/{stem}.npz"
            (staging / "companions").mkdir(exist_ok=True)
            result.to_npz(staging / path)
        out[f"companion:{name}"] = path
    return out


def _file_stem(label: str) -> str:
    """A file name for a companion's label: letters, digits, '.', '+', '_' kept, every
    other run of characters one '-' (``"PI, K_i per second"`` → ``PI-K_i-per-second``)."""
    import re

    stem = re.sub(r"[^A-Za-z0-9.+_]+", "-", label).strip("-.")
    return stem or "companion"


def _locator(staging: Path, final: Path) -> Callable[[str], Path]:
    """Where an artifact named under ``final`` is while it is still under ``staging``."""
    prefix = str(final)

    def locate(path: str) -> Path:
        if path == prefix or path.startswith(prefix + "/"):
            return staging / Path(path).relative_to(final)
        return Path(path)

    return locate


def write_runs_atomically(runs: list[tuple[str, Run]], base: Path, title: str) -> tuple[Path, dict[str, dict[str, str]], Path]:
    """Several runs (label, run) and one report as one new directory ``base`` (or its first
    free numbered sibling), ``<dir>/<label>/…`` and ``<dir>/report.html``, written
    atomically. Returns (the directory, artifacts per label, the report's path)."""
    final = fresh_name(base)
    with staged_dir(final) as staging:
        artifacts = {label: _write_run_files(run, staging / label, final / label, None) for label, run in runs}
        write_report([(run, artifacts[label]) for label, run in runs], staging / "report.html", title,
                     locate=_locator(staging, final), labels=[label for label, _ in runs])
    return final, artifacts, final / "report.html"


def write_report(runs: Iterable[tuple[Run, dict[str, str]]], path: Path, title: str = "forcecontrol report",
                 locate: Callable[[str], Path] | None = None, labels: Sequence[str | None] | None = None) -> Path:
    """One HTML page: per run its description (:meth:`~forcecontrol.scenarios.base.Scenario.describe`),
    overrides with their defaults, figures (embedded), claims, metrics (with their units)
    and parameters (every field by dotted path, the overridden ones marked beside their
    defaults); a stopped run is marked with its stop. Numbers are written to 4 significant
    digits (the JSON files keep them whole). ``labels`` names the runs (compare's
    ``NAME@LABEL``; the scenario's name where None): each section is headed "label —
    scenario" and anchored by its label, made unique. Published whole (never half a file).
    ``locate`` maps an artifact's recorded path to where the file is now (staging)."""
    locate = locate or Path
    runs = list(runs)
    names = list(labels) if labels is not None else [None] * len(runs)
    if len(names) != len(runs):
        raise ValueError(f"labels: expected one per run ({len(runs)}), got {len(names)}")
    entries = [(run, artifacts, label or run.scenario.name) for (run, artifacts), label in zip(runs, names)]
    anchors = _unique_anchors([label for _, _, label in entries])
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>{_e(title)}</title>",
        "<style>body{font-family:sans-serif;max-width:1000px;margin:2em auto;color:#222}"
        "table{border-collapse:collapse;margin:.5em 0 1.5em}td,th{border:1px solid #ccc;padding:.3em .6em;"
        "text-align:left;vertical-align:top;font-size:90%}td.num{text-align:right;font-variant-numeric:tabular-nums}"
        ".ok{color:#070}.fail{color:#b00;font-weight:bold}.dev{color:#a60}.over{color:#555;font-style:italic}"
        "tr.overridden td{background:#fff4d6}img{max-width:100%}details{margin:.5em 0 1.5em}"
        "summary{cursor:pointer}</style></head><body>",
        f"<h1>{_e(title)}</h1>",
    ]
    counts = summarise(c for r, _, _ in entries for c in r.claims)
    noun = "scenario" if labels is None else "run"
    parts.append(f"<p>{summary_text(counts)}, across {len(entries)} {noun}{'' if len(entries) == 1 else 's'}.</p>")
    parts.append("<table><tr><th>run</th><th>scenario</th><th>overridden</th><th>claims</th></tr>")
    for (run, _, label), anchor in zip(entries, anchors):
        cell = summary_text(run.counts) if run.stop is None else "STOPPED: " + stop_text(run.stop)
        over = ", ".join(f"{p} = {value_text(v)}" for p, v in run.overrides.items()) or "—"
        parts.append(
            f"<tr><td><a href='#{_e(anchor)}'>{_e(label)}</a></td><td>{_e(run.scenario.name)}</td>"
            f"<td><span class='over'>{_e(over)}</span></td>"
            f"<td class='{'ok' if run.passed else 'fail'}'>{_e(cell)}</td></tr>"
        )
    parts.append("</table>")
    for (run, artifacts, label), anchor in zip(entries, anchors):
        parts += _run_section(run, artifacts, label, anchor, locate)
    parts.append("</body></html>")
    with atomic_new(path) as fh:
        fh.write("\n".join(parts))
    return path


def _e(text: object) -> str:
    return html.escape(str(text))


def _unique_anchors(labels: list[str]) -> list[str]:
    """An HTML id per label (letters, digits, '-', '_' and '.'; others become '-'), made
    unique by a numbered suffix (``name``, ``name-2``, …)."""
    out: list[str] = []
    for label in labels:
        base = re.sub(r"[^A-Za-z0-9_.\-]", "-", label) or "run"
        anchor, k = base, 1
        while anchor in out:
            k += 1
            anchor = f"{base}-{k}"
        out.append(anchor)
    return out


def _run_section(run: Run, artifacts: dict[str, str], label: str, anchor: str,
                 locate: Callable[[str], Path]) -> list[str]:
    sc = run.scenario
    heading = _e(sc.name) if label == sc.name else f"{_e(label)} — {_e(sc.name)}"
    parts = [f"<h2 id='{_e(anchor)}'>{heading}</h2>",
             f"<p>{_e(sc.describe())}<br><small>source: {_e(sc.source)}</small></p>"]
    if run.stop is not None:
        parts.append(f"<p class='fail'>This run ended early: {_e(stop_text(run.stop))}. Its data up to "
                     "the event are kept (partial); its claims were not evaluated.</p>")
    defaults = sc.override_defaults() if run.overrides else None
    if run.overrides:
        parts.append("<p class='over'>overridden fields (the claims are not measured on the scenario's own "
                     "condition):</p><table><tr><th>field</th><th>value</th><th>default</th></tr>")
        for p, v in run.overrides.items():
            default = "not known" if defaults is None else value_text(defaults.get(p))
            parts.append(f"<tr class='overridden'><td><code>{_e(p)}</code></td><td>{_e(value_text(v))}</td>"
                         f"<td>{_e(default)}</td></tr>")
        parts.append("</table>")
    for key in ["figure"] + sorted(k for k in artifacts if k.startswith("figure:")):
        fig = artifacts.get(key)
        if fig and locate(fig).is_file():
            data = base64.b64encode(locate(fig).read_bytes()).decode()
            parts.append(f"<img alt='{_e(label)} {_e(key)}' src='data:image/png;base64,{data}'>")
    parts.append("<table><tr><th>claim</th><th>status</th><th>measured</th><th>expected</th><th>source</th></tr>")
    for c in run.claims:
        cls = {"reproduced": "ok", "deviates": "dev"}.get(c.status, "fail")
        reason = ""
        if c.reason:
            evidence = f" (evidence: {_e(c.evidence)})" if c.evidence else ""
            reason = f"<br><small>deviation: {_e(c.reason)}{evidence}</small>"
        parts.append(
            f"<tr><td>{_e(c.name)}{reason}</td><td class='{cls}'>{_e(c.status)}"
            f"{' (overridden)' if c.overridden else ''}</td>"
            f"<td>{_e(value_text(c.value))}</td><td>{_e(c.expected)}</td><td>{_e(c.source)}</td></tr>"
        )
    parts.append("</table><table><tr><th>metric</th><th>value</th><th>unit</th></tr>")
    for k, v in run.result.metrics().items():
        parts.append(f"<tr><td>{_e(k)}</td><td class='num'>{_e(metric_text(k, v))}</td><td>{_e(metric_unit(k))}</td></tr>")
    parts.append("</table>")
    parts += _parameters(run, defaults)
    return parts


def _parameters(run: Run, defaults: dict[str, Any] | None) -> list[str]:
    """Every field of the run's scenario by dotted path, in a collapsed <details>; the
    overridden ones (at or under an overridden path) marked, with their defaults."""
    rows = flatten(run.scenario.as_data())
    over = list(run.overrides)

    def overriding(path: str) -> str | None:
        return next((p for p in over if path == p or path.startswith(p + ".")), None)

    n_over = sum(overriding(p) is not None for p, _ in rows)
    parts = [f"<details><summary>parameters: {len(rows)} fields"
             f"{f', {n_over} overridden' if n_over else ''}</summary>",
             "<table><tr><th>field</th><th>value</th><th>default</th></tr>"]
    for path, value in rows:
        by = overriding(path)
        if by is None:
            parts.append(f"<tr><td><code>{_e(path)}</code></td><td>{_e(value_text(value))}</td><td></td></tr>")
            continue
        if defaults is None:
            default = "not known"
        else:
            base = defaults.get(by, MISSING)
            default = value_text(base if path == by else lookup(base, path[len(by) + 1:]))
        parts.append(f"<tr class='overridden'><td><code>{_e(path)}</code></td><td>{_e(value_text(value))} "
                     f"<span class='over'>(overridden)</span></td><td>{_e(default)}</td></tr>")
    parts.append("</table></details>")
    return parts
