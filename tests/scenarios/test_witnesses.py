"""Every claim of every registered scenario has a witness, and every witness works.

For each scenario: the run under ``witness_base`` alone (usually a shortened run) gives
each claim its own status, reproduced or a documented deviation, never a failure; and
under each witness's perturbation (on top of the base) the named claim comes out with the
status the witness expects (``fails``; for a deviation, ``reproduced`` where its reason
says the paper's statement is restored). A claim without a witness fails the test.
"""

from __future__ import annotations

import pytest

from forcecontrol.claims import DEVIATES, FAILS, REPRODUCED
from forcecontrol.scenarios import apply_overrides, get_scenario
from forcecontrol.scenarios.base import scenario_classes

def _names() -> list[str]:
    return sorted(scenario_classes())


@pytest.mark.parametrize("name", _names())
def test_every_claim_has_a_working_witness(name: str) -> None:
    cls = scenario_classes()[name]
    base = apply_overrides(get_scenario(name), dict(cls.witness_base))
    run = base.run()
    statuses = {c.name: c.status for c in run.claims}
    assert statuses, f"{name}: no claims"
    failing = {n: s for n, s in statuses.items() if s == FAILS}
    assert not failing, f"{name}: claims fail on the witness base {cls.witness_base}: {failing}"
    witnessed = {w.claim for w in cls.witnesses}
    missing = set(statuses) - witnessed
    assert not missing, f"{name}: claims without a witness: {sorted(missing)}"
    unknown = witnessed - set(statuses)
    assert not unknown, f"{name}: witnesses name claims the run does not make: {sorted(unknown)}"
    for w in cls.witnesses:
        if w.expect == REPRODUCED:
            assert statuses[w.claim] == DEVIATES, (
                f"{name}: {w.claim!r}: a witness that expects 'reproduced' belongs to a deviation")
        perturbed = apply_overrides(get_scenario(name), {**cls.witness_base, **w.overrides}).run()
        got = {c.name: c.status for c in perturbed.claims}
        assert w.claim in got, f"{name}: under {dict(w.overrides)} the claim {w.claim!r} is not made"
        assert got[w.claim] == w.expect, (
            f"{name}: under {dict(w.overrides)} ({w.why}) the claim {w.claim!r} is {got[w.claim]}, "
            f"expected {w.expect}")

