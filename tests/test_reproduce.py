"""`forcecontrol reproduce` of every scenario with its defaults: no claim fails, the report
names each scenario, and the numbers quoted in README.md and docs/ are the ones this run gives:
the generated blocks and every marked number (``<!-- measured: ... -->``), both written from it
by ``python -m forcecontrol.docs``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from forcecontrol.docs import (
    CLAIMS_KEY,
    README_KEY,
    claims_block,
    document_pages,
    generated_block,
    readme_table,
    stale_measured,
)
from forcecontrol.scenarios.base import scenario_names

ROOT = Path(__file__).resolve().parents[1]


def test_every_scenario_reproduces_and_the_documents_quote_this_run(tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    r = subprocess.run([sys.executable, "-m", "forcecontrol.cli", "reproduce", "--jobs", "2", "--out", str(tmp_path),
                        "--json"], capture_output=True, text=True, env=env, timeout=1200)
    report = json.loads(r.stdout)
    failing = [(s["scenario"], c["name"], c["value"]) for s in report["scenarios"] for c in s["claims"]
               if c["status"] == "fails"]
    assert r.returncode == 0 and not failing, failing or r.stderr[-2000:]
    assert [s["scenario"] for s in report["scenarios"]] == scenario_names()
    for s in report["scenarios"]:
        assert s["claims"], f"{s['scenario']}: no claims"
        for c in s["claims"]:
            assert c["status"] != "deviates" or (c["reason"] and c["evidence"]), (s["scenario"], c["name"])
            assert not c["overridden"]
    html = Path(report["report"]).read_text()
    assert all(f"id='{name}'" in html for name in scenario_names())

    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert generated_block(readme, README_KEY) == readme_table(report).strip(), (
        "README.md's scenario table is stale: regenerate it with `python -m forcecontrol.docs REPRODUCE.json`")
    for s in report["scenarios"]:
        page = ROOT / "docs" / "scenarios" / f"{s['scenario']}.md"
        assert page.is_file(), f"{page.name}: every scenario has its page in docs/scenarios/"
        assert generated_block(page.read_text(encoding="utf-8"), CLAIMS_KEY) == claims_block(s).strip(), (
            f"{page.name}: the claims block is stale: regenerate it with `python -m forcecontrol.docs REPRODUCE.json`")
    # every number marked `<!-- measured: SCENARIO / CLAIM / KEY -->` in README.md and docs/ is this run's
    stale = [p for page in document_pages(ROOT) if page.is_file()
             for p in stale_measured(page.read_text(encoding="utf-8"), report, str(page.relative_to(ROOT)))]
    assert not stale, ("marked numbers are stale or name nothing (regenerate with "
                       "`python -m forcecontrol.docs REPRODUCE.json`):\n" + "\n".join(stale))


def test_the_workers_get_the_longest_scenarios_first_and_the_costs_name_scenarios():
    """Scheduling only: the expected-cost table names registered scenarios, the order handed
    to the workers is by decreasing expected cost with unlisted scenarios (a typical cost)
    in their given order; the runs' order is the one asked for (the test above)."""
    from forcecontrol.reproduce import _EXPECTED_SECONDS, _TYPICAL_SECONDS, _longest_first

    names = scenario_names()
    assert set(_EXPECTED_SECONDS) <= set(names)
    order = _longest_first(names)
    assert sorted(order) == sorted(names)
    costs = [_EXPECTED_SECONDS.get(n, _TYPICAL_SECONDS) for n in order]
    assert costs == sorted(costs, reverse=True)
    assert order[0] == max(_EXPECTED_SECONDS, key=_EXPECTED_SECONDS.__getitem__)
    unlisted = [n for n in names if n not in _EXPECTED_SECONDS]
    assert [n for n in order if n in unlisted] == unlisted
