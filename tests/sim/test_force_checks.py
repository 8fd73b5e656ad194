"""The per-step force checks of ``simulate``: the bound that skips the contact-by-contact
checks never hides a contact that is non-finite, beyond ``sim.force_limit`` (a divergence)
or beyond ``sim.contact_force_stop`` (a safety stop)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from forcecontrol.errors import SafetyStop, SimulationDiverged
from forcecontrol.sim.simulate import _check_finite, _check_force_stop, _check_forces


def _outcome(fn, *args):
    try:
        fn(*args)
    except (SimulationDiverged, SafetyStop) as exc:
        return type(exc).__name__, str(exc)
    return None


@pytest.mark.parametrize("n_contacts, n_constraints", [(1, 0), (2, 1), (0, 2)])
def test_the_checks_raise_exactly_where_the_contact_by_contact_checks_do(n_contacts, n_constraints):
    plant = SimpleNamespace(contacts=[SimpleNamespace(name=f"c{i}") for i in range(n_contacts)],
                            constraints=[SimpleNamespace(name=f"r{i}") for i in range(n_constraints)])
    rng = np.random.default_rng(7)
    fmax, fstop = 100.0, 60.0
    raised = 0
    for trial in range(400):
        w = rng.normal(0.0, 45.0, (n_contacts, 6))
        cw = rng.normal(0.0, 45.0, (n_constraints, 6))
        if trial % 40 == 0 and w.size:
            w[0, trial % 6] = math.nan
        if trial % 50 == 1:  # a force exactly on a limit: not beyond it
            (w if w.size else cw)[0, :3] = (fstop, 0.0, 0.0)
        expected = _outcome(_check_finite, 0.1, w, cw, fmax, plant) or _outcome(_check_force_stop, 0.1, w, cw, fstop, plant)
        assert _outcome(_check_forces, 0.1, w, cw, fmax, fstop, plant) == expected
        raised += expected is not None
    assert 0 < raised < 400  # both outcomes were exercised
