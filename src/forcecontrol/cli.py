"""The ``forcecontrol`` command line: list, run, compare, reproduce, sweep, tune, bode.

User mistakes (unknown scenario, bad override, wrong shape, a gain that is not positive
definite, an unknown frame, a malformed URDF) print one line and exit with code 2.
"""

from __future__ import annotations

import math
import re
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

import click

from ._io import to_json
from .claims import summarise, summary_text
from .errors import ConfigError, ForceControlError, ModelError, SimulationDiverged

EXIT_CLAIM_FAILED = 1
EXIT_USAGE = 2


def _fail(message: str, code: int = EXIT_USAGE) -> None:
    click.echo(f"forcecontrol: error: {message}", err=True)
    sys.exit(code)


@contextmanager
def _user_errors() -> Iterator[None]:
    try:
        yield
    except (ConfigError, ModelError) as exc:
        _fail(str(exc))
    except OSError as exc:  # an output folder that cannot be made or written
        where = f" {exc.filename!r}" if getattr(exc, "filename", None) else ""
        _fail(f"output:{where} {exc.strerror or exc}")
    except SimulationDiverged as exc:
        _fail(str(exc), 1)
    except ForceControlError as exc:
        _fail(str(exc), 1)


@contextmanager
def _progress(label: str) -> Iterator:
    """A progress bar on a terminal; silence elsewhere."""
    if not sys.stderr.isatty():
        yield None
        return
    with click.progressbar(length=1000, label=label, file=sys.stderr) as bar:
        state = {"done": 0}

        def update(fraction: float) -> None:
            target = int(fraction * 1000)
            if target > state["done"]:
                bar.update(target - state["done"])
                state["done"] = target

        yield update


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="forcecontrol")
def main() -> None:
    """Robot interaction control: run force-control scenarios and check the papers' claims."""


@main.command("list")
@click.argument("controller", required=False)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def list_cmd(controller: str | None, as_json: bool) -> None:
    """List the scenarios and the controllers; with CONTROLLER, that controller's gains
    (name, unit, default, meaning). ``--json`` gives every controller's gains."""
    from .control import CATALOGUE, controller_summary
    import textwrap

    from .control.gains import gain_rows
    from .scenarios.base import has_linear_model, scenario_classes

    def entry(n: str, c: type) -> dict:
        return {"name": n, "summary": controller_summary(c), "module": c.__module__, "gains": gain_rows(c)}

    if controller is not None:
        with _user_errors():
            if controller not in CATALOGUE:
                raise ConfigError(f"controller: expected one of {list(CATALOGUE)}, got {controller!r}")
        one = entry(controller, CATALOGUE[controller])
        if as_json:
            click.echo(to_json(one))
            return
        click.echo(f"{controller}: {one['summary']}")
        for g in one["gains"]:
            default = g["default"]
            shown = default if isinstance(default, str) and default.startswith("required") else f"default {default!r}"
            click.echo(f"  {g['name']} [{g['unit']}], {shown}")
            click.echo(textwrap.fill(g["meaning"], 96, initial_indent="      ", subsequent_indent="      "))
        return
    classes = scenario_classes()
    scenarios: list[dict[str, Any]] = [
        {"name": n, "summary": c.summary, "source": c.source, "linear_model": has_linear_model(c)}
        for n, c in sorted(classes.items())]
    controllers = [entry(n, c) for n, c in CATALOGUE.items()]
    if as_json:
        click.echo(to_json({"scenarios": scenarios, "controllers": controllers}))
        return
    width = max(len(x["name"]) for x in scenarios + controllers)
    click.echo("scenarios ([bode]: has a linear model of its loops, for forcecontrol bode):")
    for x in scenarios:
        click.echo(f"  {x['name'].ljust(width)}  {'[bode] ' if x['linear_model'] else ''}{x['summary']}")
    click.echo("controllers (forcecontrol list CONTROLLER: its gains with their units):")
    for x in controllers:
        click.echo(f"  {x['name'].ljust(width)}  {x['summary']}")


def _overrides(assignments: tuple[str, ...], config: str | None) -> dict:
    """The overrides of ``--config FILE`` then each ``--set``, the last assignment of a path
    winning."""
    from .scenarios.overrides import load_yaml, merge_overrides, parse_assignment

    groups = [load_yaml(config)] if config else []
    groups += [dict([parse_assignment(a)]) for a in assignments]
    return merge_overrides(*groups)


def _build_scenario(name: str, assignments: tuple[str, ...], config: str | None):
    """The scenario NAME, or the task of the file NAME (``*.yaml``: :mod:`forcecontrol.task`),
    with the overrides applied."""
    from .scenarios.base import get_scenario
    from .scenarios.overrides import apply_overrides
    from .task import is_task_file, load_task

    if is_task_file(name):
        return load_task(name, _overrides(assignments, config))
    return apply_overrides(get_scenario(name), _overrides(assignments, config))


def _all_margins(name: str, models: dict, overrides: dict) -> dict:
    """``loop_margins`` of every loop; a loop double precision cannot analyse is a
    ConfigError naming the overridden field that made it so and the range of that field
    the analysis resolves (found by bisection, on a log scale, from the field's default)."""
    from .analysis.linear_models import NotAnalysable, loop_margins

    margins = {}
    for label, L in models.items():
        try:
            margins[label] = loop_margins(L)
        except NotAnalysable as exc:
            raise ConfigError(_not_analysable(name, label, overrides, str(exc))) from None
    return margins


def _analysable(name: str, overrides: dict, label: str | None = None) -> bool:
    """Whether every loop (or the loop ``label`` where the models have it) of ``name`` with
    ``overrides`` has margins."""
    from .analysis.linear_models import loop_margins
    from .scenarios.base import get_scenario
    from .scenarios.overrides import apply_overrides

    try:
        models = apply_overrides(get_scenario(name), overrides).linear_models()
        for L in ([models[label]] if label in models else models.values()):
            loop_margins(L)
    except Exception:  # noqa: BLE001 - any failure: not analysable at this value
        return False
    return True


def _not_analysable(name: str, label: str, overrides: dict, reason: str) -> str:
    """One line: the field, its value, the loop and why, and the range the analysis resolves."""
    from .scenarios.base import get_scenario
    from .sweep import field_value

    reason = reason.removeprefix("L: ")
    given = ", ".join(f"{p}={v!r}" for p, v in overrides.items()) or "the defaults"
    for path, value in reversed(list(overrides.items())):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            continue
        try:
            default = field_value(get_scenario(name), path)
        except ConfigError:
            continue
        others = {p: v for p, v in overrides.items() if p != path}
        if isinstance(default, bool) or not isinstance(default, (int, float)) or value == default \
                or not _analysable(name, {**others, path: default}, label) or _analysable(name, overrides, label):
            continue
        ok, not_ok = _bisect_bound(name, others, path, float(default), float(value), label)
        side = "up to" if value > default else "down to"
        return (f"{path}: {value:g} gives a loop the linear analysis cannot resolve ({label}: {reason}); "
                f"with the other fields as given, {path} can be analysed from its default {default:g} {side} "
                f"{ok:.2g} (not at {not_ok:.2g})")
    return f"{given}: a loop the linear analysis cannot resolve ({label}: {reason})"


def _bisect_bound(name: str, others: dict, path: str, good: float, bad: float, label: str,
                  steps: int = 7) -> tuple[float, float]:
    """(last analysable, first not) values of ``path`` between ``good`` and ``bad`` after
    ``steps`` halvings (on a log scale where both have one sign, else linear)."""
    log = good * bad > 0.0
    if log:
        sign, lo, hi = math.copysign(1.0, good), math.log10(abs(good)), math.log10(abs(bad))
    else:
        sign, lo, hi = 1.0, good, bad
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if _analysable(name, {**others, path: sign * 10.0 ** mid if log else mid}, label):
            lo = mid
        else:
            hi = mid
    return (sign * 10.0 ** lo, sign * 10.0 ** hi) if log else (lo, hi)


def _check_out(out: str | None) -> None:
    """Refuse an ``--out`` that names a file, or lies under one, before anything runs."""
    if out is None:
        return
    path = Path(out)
    for place in (path, *path.parents):  # the nearest that exists must be a directory
        if place.exists():
            if place.is_dir():
                return
            what = "a file" if place == path else f"within {str(place)!r}, a file"
            raise ConfigError(f"--out: expected a directory, got {out!r} ({what})")


@main.command("run")
@click.argument("name")
@click.option("--set", "assignments", multiple=True, metavar="PATH=VALUE", help="Override a field, e.g. controller.K_Pp=500.")
@click.option("--config", metavar="FILE", help="YAML file of overrides.")
@click.option("--out", metavar="DIR", help="Write data, figure, summary and report under DIR/NAME.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def run_cmd(name: str, assignments: tuple[str, ...], config: str | None, out: str | None, as_json: bool) -> None:
    """Run one scenario, or a task file (NAME ending .yaml: your robot, contact, sensor,
    controller and spec; see docs/tasks.md), and check its claims (a task's: its spec).

    A run that ends early (a safety stop, or a divergence) is not checked: with --out its
    data up to the event are written, marked as stopped (summary.json "status" and "stop",
    and the report); exit 1.
    """
    from .report import write_new_run

    diverged: SimulationDiverged | None = None
    with _user_errors():
        _check_out(out)
        scenario = _build_scenario(name, assignments, config)
        name = scenario.name  # a task file's run is named by its stem
        with _progress(name) as progress:
            try:
                run = scenario.run(progress)
            except SimulationDiverged as exc:
                if getattr(exc, "run", None) is None:
                    raise
                run, diverged = exc.run, exc  # type: ignore[attr-defined]
        artifacts: dict[str, str] = {}
        if out:
            _, artifacts = write_new_run(run, Path(out) / name, f"forcecontrol: {name}")
    if as_json:
        click.echo(to_json(run.as_dict(artifacts)))
    else:
        _print_run(run, detailed=True)
        if out:
            click.echo(f"report: {artifacts['report']}")
    if diverged is not None:
        click.echo(f"forcecontrol: error: {diverged}", err=True)
    sys.exit(0 if run.passed else EXIT_CLAIM_FAILED)


@main.command("reproduce")
@click.argument("names", nargs=-1, metavar="[NAME ...]")
@click.option("--out", metavar="DIR", default="results", show_default=True, help="Directory for the report.")
@click.option("--jobs", type=click.IntRange(min=1), help="Worker processes [default: the number of cores].")
@click.option("--plant", type=click.Choice(["mujoco"]),
              help="Also run each scenario on this plant (sim.plant) and compare the claims one by one.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def reproduce_cmd(names: tuple[str, ...], out: str, jobs: int | None, plant: str | None, as_json: bool) -> None:
    """Run every scenario (or the NAMEs given) with its defaults, check every claim, write one
    HTML report. Each claim is reproduced, deviates (a documented non-reproduction, with its
    reason) or fails; "k/N name" lines on stderr show progress.

    With --plant mujoco, each scenario runs on the project's plant and on MuJoCo, and each
    claim's status and value on both are printed (a scenario MuJoCo cannot express is
    listed with the reason); comparison.json is written under DIR/reproduce-mujoco.

    Exit 1 if any claim fails (deviations do not); with --plant, if any claim's status
    differs between the plants.
    """
    from .reproduce import reproduce
    from .report import write_report

    if plant is not None:
        _compare_plants(names, out, jobs, plant, as_json)
        return

    def done(k: int, n: int, run) -> None:
        seconds = run.result.metadata.get("wall_time_s")
        took = "" if seconds is None else f" ({seconds:.1f} s)"
        click.echo(f"[{k}/{n}] {run.scenario.name}: {summary_text(run.counts)}{took}", err=True)
        if not as_json:
            _print_run(run)

    with _user_errors():
        _check_out(out)
        root, runs = reproduce(list(names), Path(out), jobs=jobs, on_done=done)
        report = write_report(runs, root / "report.html", "forcecontrol: reproduced claims")  # published whole
    ok = all(r.passed for r, _ in runs)
    counts = summarise(c for r, _ in runs for c in r.claims)
    if as_json:
        click.echo(to_json({"scenarios": [r.as_dict(a) for r, a in runs], "counts": counts, "report": str(report)}))
    else:
        click.echo(f"claims: {summary_text(counts)}")
        click.echo(f"report: {report}")
    sys.exit(0 if ok else EXIT_CLAIM_FAILED)


def _compare_plants(names: tuple[str, ...], out: str, jobs: int | None, plant: str, as_json: bool) -> None:
    """``reproduce --plant``: the claims of each scenario on both plants, side by side."""
    from .report import fresh_dir
    from .reproduce import compare_plants

    def done(k: int, n: int, cmp) -> None:
        state = "refused" if cmp.refused else ("agree" if cmp.agrees else "DIFFER")
        click.echo(f"[{k}/{n}] {cmp.scenario}: {state}", err=True)

    with _user_errors():
        _check_out(out)
        comparisons = compare_plants(list(names), plant, jobs=jobs, on_done=done)
        claims = [c for cmp in comparisons for c in cmp.claims()]
        counts = {"claims_agree": sum(c["agree"] for c in claims), "claims_differ": sum(not c["agree"] for c in claims),
                  "scenarios_refused": sum(cmp.refused is not None for cmp in comparisons)}
        summary = {"plant": plant, "counts": counts, "scenarios": [cmp.as_dict() for cmp in comparisons]}
        directory = fresh_dir(Path(out) / f"reproduce-{plant}")
        path = directory / "comparison.json"
        path.write_text(to_json(summary, indent=2), encoding="utf-8")
    if as_json:
        click.echo(to_json({**summary, "artifacts": {"json": str(path)}}))
    else:
        for cmp in comparisons:
            if cmp.refused:
                click.echo(f"{cmp.scenario}: not run on {plant}: {cmp.refused}")
                continue
            click.echo(f"{cmp.scenario}: {'claims agree' if cmp.agrees else 'claims DIFFER'}")
            for c in cmp.claims():
                mark = "=" if c["agree"] else "≠"
                click.echo(f"  [{mark}] {c['name']}: ours {c['ours']} {_fmt(c['value_ours'])}; "
                           f"{plant} {c['theirs']} {_fmt(c['value_theirs'])}")
        click.echo(f"{plant}: {counts['claims_agree']} claims agree, {counts['claims_differ']} differ; "
                   f"{counts['scenarios_refused']} scenarios not expressible")
        click.echo(f"comparison: {path}")
    sys.exit(0 if counts["claims_differ"] == 0 else EXIT_CLAIM_FAILED)


def _compare_entries(entries: tuple[str, ...], assignments: tuple[str, ...]) -> list[tuple[str, str, dict]]:
    """(label, scenario name, overrides) of each ``NAME`` or ``NAME@LABEL``, with the
    ``--set [LABEL:]PATH=VALUE`` that apply to it (no label: every entry)."""
    from .scenarios.overrides import parse_assignment

    parsed: list[tuple[str, str, dict]] = []
    for entry in entries:
        name, _, label = entry.partition("@")
        label = label if "@" in entry else name
        if not name or not label or not _LABEL_OK.fullmatch(label):
            raise ConfigError(f"compare: expected NAME or NAME@LABEL (a label of letters, digits, '_' and '-', "
                              f"starting with a letter or digit), got {entry!r}")
        if any(label == p[0] for p in parsed):
            raise ConfigError(f"compare: {label!r} is named twice; give each a label, e.g. {name}@a {name}@b")
        parsed.append((label, name, {}))
    labels = [p[0] for p in parsed]
    for text in assignments:
        target, path_value = None, text
        head = text.split("=", 1)[0]
        if ":" in head:
            target, path_value = text.split(":", 1)
            if target not in labels:
                raise ConfigError(f"--set {text}: {target!r} is not a label of this comparison; labels are {labels}")
        path, value = parse_assignment(path_value)
        for label, _, overrides in parsed:
            if target is None or target == label:
                overrides.pop(path, None)  # applied in the order last given
                overrides[path] = value
    return parsed


_LABEL_OK = re.compile(r"[A-Za-z0-9][A-Za-z0-9_\-]*")  # a folder name under DIR/compare: no dots


@main.command("compare")
@click.argument("entries", nargs=-1, required=True, metavar="NAME[@LABEL] ...")
@click.option("--set", "assignments", multiple=True, metavar="[LABEL:]PATH=VALUE",
              help="Override a field of the entry LABEL (or of every entry without LABEL:).")
@click.option("--out", metavar="DIR", help="Write each run and one HTML report under DIR/compare.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def compare_cmd(entries: tuple[str, ...], assignments: tuple[str, ...], out: str | None, as_json: bool) -> None:
    """Run several scenarios, check their claims, print one table of claims and metrics.

    Each entry is NAME or NAME@LABEL (NAME a scenario, or a task file TASK.yaml); the label
    (NAME when none is given) names the entry
    in the table, in --set and in the output folders, so the same scenario may be compared
    with itself under different overrides:

      forcecontrol compare demo-impedance-planar@soft demo-impedance-planar@stiff
        --set stiff:surface.stiffness=1e5 --set sim.duration=2

    Exit 1 if any claim fails or a run stops early (its data up to the event are written
    with --out, marked as stopped).
    """
    from .report import write_runs_atomically
    from .sweep import load_scenario

    with _user_errors():
        _check_out(out)
        plan = _compare_entries(entries, assignments)
        scenarios = []
        for label, name, overrides in plan:
            try:  # a scenario's name or a task file
                scenarios.append((label, load_scenario(name, overrides)))
            except ConfigError as exc:
                raise ConfigError(f"compare {label}: {exc}") from None
        runs = []
        diverged: list[tuple[str, SimulationDiverged]] = []
        for label, scenario in scenarios:
            with _progress(label) as progress:
                try:
                    runs.append((label, scenario.run(progress)))
                except SimulationDiverged as exc:
                    if getattr(exc, "run", None) is None:
                        raise
                    runs.append((label, exc.run))  # type: ignore[attr-defined]
                    diverged.append((label, exc))
        artifacts: dict[str, dict[str, str]] = {label: {} for label, _ in runs}
        report = None
        if out:
            _, artifacts, report = write_runs_atomically(runs, Path(out) / "compare",
                                                         "forcecontrol: " + ", ".join(label for label, _ in runs))
    ok = all(run.passed for _, run in runs)
    if as_json:
        click.echo(to_json({"scenarios": [{"label": label, **run.as_dict(artifacts[label])} for label, run in runs],
                            "report": None if report is None else str(report)}))
    else:
        _print_comparison(runs)
        if report is not None:
            click.echo(f"report: {report}")
    for label, err in diverged:
        click.echo(f"forcecontrol: error: {label}: {err}", err=True)
    sys.exit(0 if ok else EXIT_CLAIM_FAILED)


def _print_comparison(runs) -> None:
    """One table: a column per entry, headed by its label (NAME@LABEL); rows: scenario, every overridden path
    (its value in each entry, "(default)" where the entry keeps it), claims
    reproduced/deviate/fail, every metric; then each entry's description and the claims
    that do not hold."""
    from ._format import lookup, value_text

    header = ["", *(label for label, _ in runs)]
    rows = [["scenario", *(run.scenario.name for _, run in runs)]]
    data = [run.scenario.as_data() for _, run in runs]
    for path in dict.fromkeys(p for _, run in runs for p in run.overrides):
        rows.append([f"= {path}", *(value_text(run.overrides[path]) if path in run.overrides else
                                    f"{value_text(lookup(d, path))} (default)" for (_, run), d in zip(runs, data))])
    rows.append(["claims reproduced/deviate/fail",
                 *("{reproduced}/{deviates}/{fails}".format(**run.counts) if run.stop is None else "stopped"
                   for _, run in runs)])
    metrics = [run.result.metrics() for _, run in runs]
    for key in dict.fromkeys(k for m in metrics for k in m):
        rows.append([key, *(_fmt(m[key]) if key in m else "-" for m in metrics)])
    _print_table(header, rows)
    for label, run in runs:
        click.echo(f"  {label}: {run.scenario.describe()}")
    for label, run in runs:
        if run.stop is not None:
            click.echo(f"  [STOP] {label}: {_stop_line(run.stop)}; claims not evaluated")
        for c in run.claims:
            if not c.holds:
                click.echo(f"  [{_MARK[c.status].strip()}] {label}: {c.name}: {_fmt(c.value)} "
                           f"(expected {c.expected}; {c.source})")


def _fmt(value) -> str:
    """A value for the terminal: numbers to 4 significant digits, lists and dicts element-wise
    (:func:`forcecontrol._format.value_text`)."""
    from ._format import value_text

    return value_text(value)


def _print_table(header: list[str], rows: list[list[str]]) -> None:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    for r in [header, *rows]:
        click.echo("  ".join(str(x).ljust(w) for x, w in zip(r, widths)).rstrip())


@main.command("sweep")
@click.argument("name")
@click.option("--grid", "grids", multiple=True, metavar="PATH=a:b:n",
              help="n points from a to b (whole numbers where the field is one), e.g. controller.K_Pp=200:800:4.")
@click.option("--values", "value_lists", multiple=True, metavar="PATH=v1,v2,...", help="Listed values of a field (a list-valued field in brackets: q0=[-0.6,1.6],[-0.5,1.5]).")
@click.option("--backend", type=click.Choice(["local", "dask"]), default="local", show_default=True,
              help="local: separate processes; dask: a dask.distributed local cluster.")
@click.option("--workers", type=click.IntRange(min=1), help="Parallel workers [default: CPU count, at most the points].")
@click.option("--out", metavar="DIR", help="Write sweep.csv and sweep.json under DIR/sweep-NAME.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def sweep_cmd(name: str, grids: tuple[str, ...], value_lists: tuple[str, ...], backend: str, workers: int | None,
              out: str | None, as_json: bool) -> None:
    """Run NAME (a scenario, or a task file TASK.yaml) at every point of the Cartesian product of the grids, claims checked.

    A point that raises (e.g. a diverging simulation), or whose worker process dies, is
    reported in its row and the sweep goes on. With --out, rows are written as they
    complete: until the sweep finishes they are in sweep.partial.csv and sweep.json says
    "complete": false (so after Ctrl-C, exit 130, the finished rows are kept, marked
    incomplete); sweep.csv is written when every point has finished. Rows are in point order (the last axis varies fastest); each point's overrides
    are applied in the order of the options (--grid first, then --values). Example:

      forcecontrol sweep demo-impedance-planar --grid controller.K_Pp=500:2000:4 --values seed=0,1

    Exit 1 if any point's claim fails or a point raised.
    """
    from .report import fresh_dir
    from .sweep import SweepWriter, build_axes, grid_points, load_scenario, run_sweep, table_metrics, validate_points

    with _user_errors():
        _check_out(out)
        base = load_scenario(name)
        axes = build_axes(base, grids, value_lists)
        points = grid_points(axes)
        validate_points(base, points)
        summary: dict[str, Any] = {"scenario": name, "axes": {ax.path: list(ax.values) for ax in axes}, "points": len(points)}
        # the files exist from the start and follow the rows as they complete: an interrupted
        # sweep keeps its finished rows in sweep.partial.csv, marked incomplete in sweep.json
        writer = SweepWriter(fresh_dir(Path(out) / f"sweep-{base.name}"), summary) if out else None
        try:
            with _progress(f"{name} ({len(points)} points)") as progress:
                rows = run_sweep(name, points, backend=backend, workers=workers, progress=progress,
                                 on_row=None if writer is None else writer.add,
                                 report=summary if writer is None else writer.summary)
        except KeyboardInterrupt:
            if writer is None:
                _fail(f"sweep {name}: interrupted; nothing was kept (give --out DIR to keep the finished rows)", 130)
            else:
                kept = writer.close(complete=False)
                _fail(f"sweep {name}: interrupted after {kept['finished']}/{len(points)} points; the finished rows are "
                      f"in {kept['artifacts']['partial_csv']}, marked incomplete in {kept['artifacts']['json']}", 130)
        if writer is not None:
            summary = writer.close(complete=True)
        else:
            summary = {**summary, "complete": True, "status": "complete", "finished": len(rows),
                       "rows": [r.as_dict() for r in rows], "artifacts": {}}
    ok = all(r.passed for r in rows)
    if as_json:
        click.echo(to_json(summary))
    else:
        metrics = table_metrics(rows)
        paths = [ax.path for ax in axes]
        header = ["#", *paths, "claims", *metrics]
        table = [[str(r.index), *(_fmt(r.overrides[p]) for p in paths),
                  "error" if r.error else f"{r.claims_held}/{len(r.claims)}",
                  *(_fmt(r.metrics[m]) if m in r.metrics else "-" for m in metrics)] for r in rows]
        _print_table(header, table)
        for r in rows:
            if r.error:
                click.echo(f"  [ERROR] point {r.index}: {r.error}")
        held = sum(r.passed for r in rows)
        click.echo(f"{name}: {held}/{len(rows)} points with every claim holding")
        click.echo(f"path: {summary.get('path', 'scalar')}")
        for note in summary.get("scalar_points", []):
            click.echo(f"  point {note['index']} on the scalar path: {note['reason']}")
        for key, path in summary["artifacts"].items():
            click.echo(f"{key}: {path}")
    sys.exit(0 if ok else EXIT_CLAIM_FAILED)


@main.command("bode")
@click.argument("name")
@click.option("--set", "assignments", multiple=True, metavar="PATH=VALUE", help="Override a field, e.g. K_f=1.")
@click.option("--config", metavar="FILE", help="YAML file of overrides.")
@click.option("--out", metavar="DIR", help="Write bode.png and margins.json under DIR/bode-NAME.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def bode_cmd(name: str, assignments: tuple[str, ...], config: str | None, out: str | None, as_json: bool) -> None:
    """Margins of the scenario's (or the task file's) linearised open loops, and their Bode
    plot.

    Per loop: whether the unity-feedback closed loop is stable (its poles), and if it is the
    gain margin (dB and ratio; the lower gain bound too for a conditionally stable loop),
    the phase margin (deg) and the crossover frequencies (rad/s). The margins bound the
    interval of gains g around 1 for which the closed loop of g L is stable, found exactly
    from the loop's polynomials (``analysis.linear_models.loop_margins``). An unstable closed
    loop is printed, not an error (exit 0). A scenario without a linear model is a usage error
    (exit 2; with --json, a JSON object with no models and the "error" is printed first).
    """
    from ._io import open_new
    from .report import fresh_dir

    with _user_errors():
        _check_out(out)
        overrides = _overrides(assignments, config)
        scenario = _build_scenario(name, assignments, config)
        source, name = name, scenario.name  # a task file's loops are named by its stem
        models = scenario.linear_models()
        if not models:
            message = f"{name} has no linear model"
            if as_json:  # the JSON still parses: no loops, and why
                click.echo(to_json({"scenario": name, "models": [], "artifacts": {}, "error": message}))
            raise ConfigError(message)
        margins = _all_margins(source, models, overrides)
        artifacts: dict[str, str] = {}
        if out:
            directory = fresh_dir(Path(out) / f"bode-{name}")
            artifacts["figure"] = str(_bode_figure(models, directory / "bode.png", name))
            artifacts["margins"] = str(directory / "margins.json")
            with open_new(artifacts["margins"]) as fh:
                fh.write(to_json(_bode_summary(name, models, margins, artifacts), indent=2))
    if as_json:
        click.echo(to_json(_bode_summary(name, models, margins, artifacts)))
    else:
        for label, m in margins.items():
            kind = "continuous" if m.dt is None else f"discrete, dt = {m.dt:g} s"
            click.echo(f"{label} ({kind}):")
            where = "|z| max" if m.dt is not None else "max Re(s)"
            extreme = max(abs(p) for p in m.closed_loop_poles) if m.dt is not None else max(p.real for p in m.closed_loop_poles)
            # near the unit circle four digits would print 1 for a pole just outside it
            shown = f"{float(extreme):.7g}" if m.dt is not None and abs(float(extreme) - 1.0) < 1e-3 else _fmt(float(extreme))
            poles = f"({len(m.closed_loop_poles)} poles, {where} = {shown})"
            if m.open_loop_unstable_poles:
                click.echo(f"  open loop    {m.open_loop_unstable_poles} unstable pole(s): the margins are the gains "
                           f"at which a closed-loop pole crosses, not Bode's reading")
            if not m.stable:
                click.echo(f"  closed loop  UNSTABLE {poles}: no margins")
                continue
            if math.isfinite(m.gain_margin):
                click.echo(f"  gain margin  {_fmt(m.gain_margin_db)} dB (x{_fmt(m.gain_margin)}) "
                           f"at the phase crossover {_fmt(m.phase_crossover_rad_per_s)} rad/s")
            else:
                click.echo("  gain margin  infinite (stable at any larger gain)")
            if m.gain_reduction_margin > 0.0:
                why = ("the open loop is unstable: feedback must be this strong to stabilise it"
                       if m.open_loop_unstable_poles else "conditionally stable")
                click.echo(f"  lower gain   x{_fmt(m.gain_reduction_margin)}: unstable below this gain ({why})")
            if math.isfinite(m.phase_margin_deg):
                click.echo(f"  phase margin {_fmt(m.phase_margin_deg)} deg at the gain crossover "
                           f"{_fmt(m.gain_crossover_rad_per_s)} rad/s")
            else:
                click.echo("  phase margin infinite (no gain crossover)")
            click.echo(f"  closed loop  stable {poles}")
        click.echo("(linear models of the force loops only: the actuators' and the safety layer's limits, the "
                   "other axes and the joints' own loops are not in them; a run can stop or oscillate where they "
                   "are stable: docs/linear-models.md)")
        for key, path in artifacts.items():
            click.echo(f"{key}: {path}")


def _bode_summary(name: str, models: dict, margins: dict, artifacts: dict) -> dict:
    return {"scenario": name, "models": [{"name": label, **margins[label].as_dict()} for label in models],
            "artifacts": dict(artifacts)}


def _bode_figure(models: dict, path: Path, title: str) -> Path:
    """Magnitude [dB] and phase [deg] against frequency [rad/s] of every loop, from
    ``control.frequency_response``; a discrete loop up to its Nyquist frequency."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import control
    import matplotlib.pyplot as plt
    import numpy as np

    from .analysis.plots import save_figure, tight_layout

    ranges = [np.asarray(control.frequency_response(L).omega) for L in models.values()]
    w_all = np.logspace(np.log10(min(r[0] for r in ranges)), np.log10(max(r[-1] for r in ranges)), 1000)
    fig, (ax_mag, ax_phase) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for label, L in models.items():
        w = w_all if control.isctime(L, strict=True) else w_all[w_all <= np.pi / L.dt]
        H = np.asarray(control.frequency_response(L, w).complex).ravel()
        ax_mag.semilogx(w, 20.0 * np.log10(np.abs(H)), label=label)
        phase = np.degrees(np.unwrap(np.angle(H)))
        # the branch that starts in (−360°, 0] at the lowest frequency, so that the phase
        # crossovers of the printed margins are where the curve meets −180°
        phase -= 360.0 * np.ceil(phase[0] / 360.0)
        ax_phase.semilogx(w, phase)
    ax_mag.set_ylabel("|L| [dB]")
    ax_phase.set_ylabel("phase of L [deg]")
    ax_phase.set_xlabel("frequency [rad/s]")
    ax_phase.axhline(-180.0, color="k", lw=0.6, ls="--")
    ax_mag.axhline(0.0, color="k", lw=0.6, ls="--")
    for ax in (ax_mag, ax_phase):
        ax.grid(True, which="both", alpha=0.3)
    ax_mag.legend(fontsize=6)
    ax_mag.set_title(f"{title}: open loops")
    tight_layout(fig)
    save_figure(fig, path)
    return path


_MARK = {"reproduced": "ok  ", "deviates": "DEV ", "fails": "FAIL"}


def _stop_line(stop: dict) -> str:
    from .report import stop_text

    return stop_text(stop)


def _print_run(run, detailed: bool = False) -> None:
    """The run's claims, one line each (numbers to 4 significant digits); ``detailed``
    (``run``): its description and each override with its default first."""
    over = f" (overridden: {', '.join(run.overrides)})" if run.overrides else ""
    if run.stop is not None:
        click.echo(f"{run.scenario.name}: STOPPED, {_stop_line(run.stop)}; claims not evaluated{over}")
    else:
        click.echo(f"{run.scenario.name}: {summary_text(run.counts)}{over}")
    if detailed:
        click.echo(f"  {run.scenario.describe()}")
        if run.overrides:
            defaults = run.scenario.override_defaults()
            click.echo("  overrides: " + ", ".join(
                f"{p} = {_fmt(v)}" + ("" if defaults is None else f" (default {_fmt(defaults[p])})")
                for p, v in run.overrides.items()))
    meta = run.result.metadata
    needed, taken = meta.get("substeps_needed", 0), meta.get("substeps")
    if isinstance(taken, int) and (needed is None or (isinstance(needed, int) and taken < needed)):
        click.echo(f"  note: sim.substeps = {taken} is below the {'more than 1000' if needed is None else needed} "
                   "physics steps per control period that the contacts' stiffness and damping need (what 'auto' "
                   "takes: ω·dt ≤ 0.1 with semi-implicit Euler, 0.3 with RK4): the integration may be inaccurate or unstable, and "
                   "the forces not to be trusted")
    speeds = meta.get("joint_speeds") or {}
    if speeds.get("exceeded"):
        fast = [f"joint {i + 1} {_fmt(m)} against {_fmt(lim)}"
                for i, (m, lim) in enumerate(zip(speeds["max_speed"], speeds["limits"])) if m > lim]
        click.echo("  note: joint speeds beyond the robot's limits (recorded, not enforced; largest |q̇| against the "
                   f"limit, rad/s or m/s): {', '.join(fast)}")
    if run.stop is not None:
        return
    if not run.claims:
        click.echo("  note: nothing was checked (a task file without a spec: section passes whatever the run "
                   "does; docs/tasks.md lists the metrics a spec can bound)")
    for c in run.claims:
        click.echo(f"  [{_MARK[c.status]}] {c.name}: {_fmt(c.value)} (expected {c.expected}; {c.source})")
        if c.reason:
            click.echo(f"         deviation: {c.reason}" + (f" ({c.evidence})" if c.evidence else ""))



@main.command("design")
@click.argument("task")
@click.option("--stiffness", metavar="LOW:HIGH", help="Contact stiffness range [N/m], e.g. 1e3:1e5 "
              "[default: the task's contact.stiffness].")
@click.option("--delay", metavar="DELAY", help="Force-sensor delay with its unit, e.g. 2ms or 0.002s (a bare number is seconds; "
              "whole control periods, at most 200) [default: the task's sensor.delay_s].")
@click.option("--margins", default="gm=2,pm=45,mt=1.5", show_default=True, metavar="gm=G,pm=P,mt=M",
              help="Required gain margin (factor, or dB), phase margin [deg], closed-loop peak (factor; inf: none).")
@click.option("--gain", "gains", multiple=True, metavar="NAME=LOW:HIGH",
              help="A free gain and its search range [default: the controller's force-loop gains, 0.05-20x the task's].")
@click.option("--objective", type=click.Choice(["bandwidth", "settling"]), default="bandwidth", show_default=True,
              help="Maximise the worst-case bandwidth, or minimise the worst-case settling time.")
@click.option("--set", "assignments", multiple=True, metavar="PATH=VALUE", help="Override a field of the task first.")
@click.option("--grid", type=click.IntRange(min=2), default=9, show_default=True,
              help="Points per free gain of the coarse grid (the search refines from its best point).")
@click.option("--no-verify", is_flag=True, help="Skip the verification runs.")
@click.option("--out", metavar="DIR", help="Write design.json and design.png under DIR/design-NAME.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def design_cmd(task: str, stiffness: str | None, delay: str | None, margins: str, gains: tuple[str, ...],
               objective: str, assignments: tuple[str, ...], grid: int, no_verify: bool, out: str | None,
               as_json: bool) -> None:
    """Design TASK's force-loop gains for a stiffness range and a sensor delay, with
    guaranteed margins: the gains that maximise the loop's worst-case bandwidth (or minimise
    its settling) while its linear model (docs/linear-models.md) keeps the gain and phase
    margins and the closed-loop peak at every stiffness of the range; then the task is run
    with them at both ends of the range and inside it. Method: docs/design.md. Example:

      forcecontrol design examples/panda_press.yaml --stiffness 1e3:1e5 --delay 2ms --margins gm=2,pm=45

    Exit 0 when a design meets the margins and every verification run settles, 1 when none
    meets them or a run does not settle, 2 on bad input.
    """
    from .design import DesignSettings, design_task, parse_delay, parse_gain, parse_margins, parse_range, write_outputs
    from .report import fresh_dir
    from .task import is_task_file

    with _user_errors():
        _check_out(out)
        if not is_task_file(task):
            raise ConfigError(f"TASK: expected a task file (.yaml), got {task!r}")
        scenario = _build_scenario(task, assignments, None)
        result = design_task(scenario, stiffness=parse_range(stiffness, "--stiffness") if stiffness else None,
                             delay_s=parse_delay(delay) if delay is not None else None,
                             requirements=parse_margins(margins), gains=[parse_gain(g) for g in gains],
                             objective=objective, settings=DesignSettings(grid=grid), verify_runs=not no_verify)
        artifacts: dict[str, str] = {}
        if out:
            artifacts = write_outputs(result, fresh_dir(Path(out) / f"design-{result.name}"))
    d = result.design
    ok = d.feasible and (no_verify or result.verified)
    if as_json:
        click.echo(to_json(result.as_dict(artifacts)))
        sys.exit(0 if ok else EXIT_CLAIM_FAILED)
    r = d.requirements
    click.echo(f"{result.name}: {result.kind} over k = {_fmt(d.stiffness_range[0])}..{_fmt(d.stiffness_range[1])} N/m, "
               f"delay {_fmt(result.delay_s * 1e3)} ms; required GM >= {_fmt(r.gain_margin)}, PM >= "
               f"{_fmt(r.phase_margin_deg)} deg, peak <= {_fmt(r.peak)}")
    if d.gains is None:
        click.echo("  no gains in the search box meet the requirements at every stiffness")
        if d.best_infeasible:
            click.echo(f"  closest: {', '.join(f'{k} = {_fmt(v)}' for k, v in d.best_infeasible['gains'].items())} "
                       f"(normalised margin {_fmt(d.best_infeasible['normalised_margin'])})")
    else:
        click.echo("  gains: " + ", ".join(f"{k} = {_fmt(v)}" for k, v in d.gains.items()))
        click.echo(f"  guaranteed on {len(d.check)} stiffnesses: GM {_fmt(d.gain_margin)} "
                   f"({_fmt(20 * math.log10(d.gain_margin)) if math.isfinite(d.gain_margin) else 'inf'} dB), "
                   f"PM {_fmt(d.phase_margin_deg)} deg, peak {_fmt(d.peak)}; worst-case stiffness "
                   f"{_fmt(d.worst_stiffness)} N/m")
        what = (f"worst-case bandwidth {_fmt(d.bandwidth_rad_per_s)} rad/s" if d.objective == "bandwidth"
                else f"worst-case settling {_fmt(d.settling_time_s)} s")
        click.echo(f"  {what} ({d.evaluations} loop evaluations, {d.rounds} round(s))")
        spec = scenario.parsed_spec
        for run in result.runs:
            m = run.metrics
            # "steady": in contact, flat within the band over the run's last 0.2 s (design.verify);
            # the task's spec, which the design does not search for, is printed beside it
            state = "steady at the end" if run.settled else ("NOT steady at the end" if run.completed else "FAILED")
            settling = m.get("force_settling_time_s")
            detail = run.error or (f"overshoot {_fmt(m.get('force_overshoot', math.nan))}, settling "
                                   f"{'never within the 2 % band' if settling is None or not math.isfinite(settling) else _fmt(settling) + ' s'}, final "
                                   f"{_fmt(m.get('force_final_N', math.nan))} N")
            click.echo(f"  [{'ok  ' if run.settled else 'FAIL'}] simulation at k = {_fmt(run.stiffness)} N/m: {state}: {detail}")
            if run.completed and spec.bounds:
                verdicts = spec.claims(m)
                held = sum(c.status == "reproduced" for c in verdicts)
                failed = [c.name.removeprefix("spec: ") for c in verdicts if c.status != "reproduced"]
                click.echo(f"         the task's spec (not part of the design): {held} of {len(verdicts)} hold"
                           + (f"; fails: {', '.join(failed)}" if failed else ""))
        click.echo("  the controller section to paste into the task file:")
        for line in result.snippet().splitlines():
            click.echo("    " + line)
    for note in d.notes:
        click.echo(f"  note: {note}")
    if artifacts:
        click.echo(f"figure: {artifacts['figure']}")
    sys.exit(0 if ok else EXIT_CLAIM_FAILED)


@main.command("tune")
@click.argument("task")
@click.option("--grid", "grids", multiple=True, metavar="PATH=a:b:n",
              help="n points from a to b, e.g. controller.gains.K_Pp=500:4000:4.")
@click.option("--values", "value_lists", multiple=True, metavar="PATH=v1,v2,...", help="Listed values of a field (a list-valued field in brackets: q0=[-0.6,1.6],[-0.5,1.5]).")
@click.option("--spec", "spec_bounds", multiple=True, metavar="METRIC=BOUND",
              help="Add or replace a bound of the spec, e.g. force_overshoot='< 0.1'.")
@click.option("--set", "assignments", multiple=True, metavar="PATH=VALUE", help="Fix a field at every point.")
@click.option("--backend", type=click.Choice(["local", "dask"]), default="local", show_default=True,
              help="local: separate processes; dask: a dask.distributed local cluster.")
@click.option("--workers", type=click.IntRange(min=1), help="Parallel workers [default: CPU count, at most the points].")
@click.option("--top", type=click.IntRange(min=1), default=10, show_default=True, help="Points shown in the table.")
@click.option("--out", metavar="DIR", help="Write tune.csv, tune.json and tune.png under DIR/tune-NAME.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def tune_cmd(task: str, grids: tuple[str, ...], value_lists: tuple[str, ...], spec_bounds: tuple[str, ...],
             assignments: tuple[str, ...], backend: str, workers: int | None, top: int, out: str | None,
             as_json: bool) -> None:
    """Sweep TASK (a task file, or a scenario's name) over a grid of gains and rank the
    points by the spec: the task's own spec: section, each --spec adding or replacing one
    bound (a scenario has none: give --spec).

    Points meeting every bound come first, by their score, the smallest normalised margin
    to any bound (higher is better); then the failing ones, by the number of bounds failed
    and the worst violation; then those that raised or stopped. Prints the top points, the
    best point's gains as YAML to paste into the task file, and its loop margins where the
    scenario has a linear model (docs/tasks.md, "Tuning"). Example:

      forcecontrol tune examples/panda_press.yaml --values motion.approach_speed_m_per_s=0.01,0.02,0.05
        --values controller.gains.K_Dp=200,300 --spec "peak_force_N=< 18"

    Files are written when every point has finished (Ctrl-C: nothing is written, exit 130).
    Exit 0 if at least one point meets the spec, 1 if none does, 2 on bad input.
    """
    from .report import fresh_dir
    from .scenarios.overrides import parse_assignment
    from .tune import ERROR, MEETS, tune, write_outputs

    with _user_errors():
        _check_out(out)
        fixed: dict[str, Any] = {}
        for a in assignments:
            path, value = parse_assignment(a)
            fixed.pop(path, None)
            fixed[path] = value
        try:
            with _progress(f"tune {Path(task).stem}") as progress:
                result = tune(task, grids, value_lists, spec_bounds, fixed, workers=workers, backend=backend,
                              progress=progress)
        except KeyboardInterrupt:
            _fail(f"tune {task}: interrupted; nothing was written", 130)
        artifacts: dict[str, str] = {}
        if out:
            artifacts = write_outputs(result, fresh_dir(Path(out) / f"tune-{result.name}"))
    if as_json:
        click.echo(to_json(result.as_dict(artifacts)))
    else:
        paths = [ax.path for ax in result.axes]
        header = ["rank", "#", *paths, *(f"{b.metric} {b.text()}" for b in result.spec.bounds), "score"]
        table = []
        for p in result.ranked[:top]:
            checks = [f"{_fmt(c.measured) if c.measured is not None else '-'} {'ok' if c.holds else 'FAIL'}"
                      for c in p.checks] if p.status != ERROR else ["error"] * len(result.spec.bounds)
            score = _fmt(p.score) if p.score is not None and math.isfinite(p.score) else "-"
            table.append([str(p.rank), str(p.index), *(_fmt(p.overrides[x]) for x in paths), *checks, score])
        _print_table(header, table)
        for p in result.ranked[:top]:
            if p.status == ERROR:
                click.echo(f"  [ERROR] point {p.index}: {p.row.error}")
        if len(result.ranked) > top:
            click.echo(f"  ... {len(result.ranked) - top} more points (--top N shows more)")
        click.echo(f"{result.name}: {result.feasible}/{len(result.ranked)} points meet the spec "
                   f"(score: the smallest normalised margin to a bound); path: {result.path}")
        best = result.best
        if best.status == ERROR:
            click.echo("best: none (every point raised or stopped)")
        else:
            verdict = "meets the spec" if best.status == MEETS else \
                f"fails {best.failed} bound(s): the nearest to the spec"
            click.echo(f"best: point {best.index}, {verdict}")
            click.echo("  " + result.snippet.rstrip().replace("\n", "\n  "))
            if result.margins is None:
                click.echo("margins: no linear model")
            else:
                for label, m in result.margins.items():
                    if "error" in m:
                        click.echo(f"margins: {label}: {m['error']}")
                        continue
                    if not m["stable"]:
                        click.echo(f"margins: {label}: closed loop UNSTABLE")
                        continue
                    gm = "inf" if m["gain_margin"] is None or not math.isfinite(m["gain_margin"]) \
                        else f"x{_fmt(m['gain_margin'])} ({_fmt(m['gain_margin_db'])} dB)"
                    pm = "inf" if m["phase_margin_deg"] is None or not math.isfinite(m["phase_margin_deg"]) \
                        else f"{_fmt(m['phase_margin_deg'])} deg"
                    line = f"margins: {label}: gain margin {gm}, phase margin {pm}"
                    if "stable_stiffness_N_per_m" in m:
                        lo, hi = m["stable_stiffness_N_per_m"]
                        line += (f"; stable for {m['stiffness_field']} from {_fmt(lo)} to "
                                 f"{'inf' if hi is None else _fmt(hi)} N/m")
                    click.echo(line)
        for key, path in artifacts.items():
            click.echo(f"{key}: {path}")
    sys.exit(0 if result.feasible else EXIT_CLAIM_FAILED)

if __name__ == "__main__":  # pragma: no cover
    main()
