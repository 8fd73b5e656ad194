"""The reduced chip's loop compiled by numba (``ReducedChip(compiled=...)``): the Python
path's trajectory bit for bit on every branch of the velocity (stiction held and broken,
vertices and the viscous minima between them, clamped and fixed normal forces), the same
divergence error, and where each path is taken."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.environments.friction import coulomb, coulomb_viscous, stiction
from forcecontrol.errors import ConfigError, SimulationDiverged
from forcecontrol.reduction.actuator_array import ActuatorArray, SupportedChip, solve_box_friction
from forcecontrol.reduction.reduced_chip import ReducedChip

pytest.importorskip("numba")

FIELDS = ("t", "q", "qd", "v", "w", "sigma")
Q0 = (0.2, -0.1, 0.05)


def _command(t, q):
    """Commands [m/s] that sweep the contact states: a slow rotation of ū plus a pull to the origin."""
    return np.array([np.sin(3.0 * t) - 0.3 * q[0], np.cos(2.0 * t) - 0.5 * q[1]])


def _reduced(law, compiled, **chip_options) -> ReducedChip:
    chip = SupportedChip(ActuatorArray.murphey_2x2(1.0), 1.0, 0.1, law, **chip_options)
    return ReducedChip(ActuatorArray.murphey_2x2(1.0), chip.normal_forces, law.mu, mu_s=law.mu_s, F_v=law.F_v,
                       compiled=compiled)


def _assert_same(a, b) -> None:
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert np.array_equal(x, y), name
        assert x.tobytes() == y.tobytes(), name  # signed zeros included


@pytest.mark.parametrize("law, chip_options, held_states", [
    (stiction(0.3, 0.5), {}, True),                                  # hysteresis held and broken
    (stiction(0.3, 0.5, F_v=0.4), {"clamp_to_supports": True}, True),  # hysteresis with a viscous part
    (coulomb_viscous(0.3, 0.4), {}, False),                          # minima between vertices
    (coulomb(0.3), {"normal_force": 2.0}, False),                    # equal normal forces: ties of the argmin
], ids=["stiction", "stiction-viscous-clamped", "viscous", "coulomb-fixed-normal"])
def test_compiled_trajectory_is_the_python_one_bit_for_bit(law, chip_options, held_states):
    python, compiled = _reduced(law, False, **chip_options), _reduced(law, True, **chip_options)
    assert not python._compiled and compiled._compiled
    a = python.simulate(Q0, 1.0, _command, log_every=1)
    b = compiled.simulate(Q0, 1.0, _command, log_every=1)
    _assert_same(a, b)
    assert len(np.unique(a.sigma)) >= 2  # the run changes contact state: more than one branch taken
    if held_states:  # a contact stuck over consecutive steps: the static hysteresis held it
        assert np.any((a.sigma[1:] == a.sigma[:-1]) & (a.sigma[1:] != 0))


def test_command_sampling_and_logging_match_at_odd_periods():
    """A control period that does not divide the duration, and logging off the period."""
    law = stiction(0.3, 0.5, F_v=0.2)
    a = _reduced(law, False).simulate(Q0, 0.237, _command, dt=1e-3, control_period=0.007, log_every=3)
    b = _reduced(law, True).simulate(Q0, 0.237, _command, dt=1e-3, control_period=0.007, log_every=3)
    _assert_same(a, b)
    assert len(a.t) == 1 + 237 // 3


def test_divergence_is_the_same_error_at_the_same_time():
    law = stiction(0.3, 0.5)
    messages = []
    for compiled in (False, True):
        with pytest.raises(SimulationDiverged) as err:
            _reduced(law, compiled).simulate(Q0, 0.1, lambda t, q: np.array([1e308, 1e308]))
        messages.append(str(err.value))
    assert messages[0] == messages[1] and "0.001" in messages[0]


def test_the_python_path_where_the_normal_forces_are_not_a_supported_chips():
    law = stiction(0.3, 0.5)
    chip = SupportedChip(ActuatorArray.murphey_2x2(1.0), 1.0, 0.1, law)
    red = ReducedChip(ActuatorArray.murphey_2x2(1.0), lambda q: chip.normal_forces(q), law.mu, mu_s=law.mu_s,
                      compiled=True)
    assert not red._compiled
    _assert_same(red.simulate(Q0, 0.2, _command), _reduced(law, True).simulate(Q0, 0.2, _command))


def test_compiled_must_be_a_bool_or_none():
    with pytest.raises(ConfigError, match="reduced.compiled"):
        ReducedChip(ActuatorArray.murphey_2x2(1.0), lambda q: np.ones(4), 0.3, compiled="yes")
    with pytest.raises(ConfigError, match="chip.compiled"):
        SupportedChip(ActuatorArray.murphey_2x2(1.0), 1.0, 0.1, stiction(0.3, 0.5), compiled="yes")


@pytest.mark.parametrize("log_every", [0, -3, 2.5])
def test_log_every_must_be_a_whole_number_of_steps(log_every):
    for compiled in (False, True):
        with pytest.raises(ConfigError, match="log_every"):
            _reduced(stiction(0.3, 0.5), compiled).simulate(Q0, 0.01, _command, log_every=log_every)


@pytest.mark.parametrize("k", [1, 3, 6])
def test_compiled_box_friction_is_the_python_sweep_bit_for_bit(k):
    rng = np.random.default_rng(k)
    G = rng.normal(size=(k, max(k - 2, 1)))  # W = G Gᵀ + 1e-3 I: near-singular where G has rank k − 2
    W = G @ G.T + 1e-3 * np.eye(k)
    w_free, bound, lam0 = rng.normal(size=k), rng.uniform(0.1, 1.0, k), rng.normal(size=k)
    for start in (None, lam0):
        a = solve_box_friction(W, w_free, bound, start, compiled=False)
        b = solve_box_friction(W, w_free, bound, start, compiled=True)
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
        assert np.all(np.abs(b) <= bound)


def test_supported_chip_with_the_compiled_friction_sweep_is_the_python_run():
    law = stiction(0.3, 0.5, F_v=0.2)
    runs = []
    for compiled in (False, True):
        chip = SupportedChip(ActuatorArray.murphey_2x2(1.0), 1.0, 0.1, law, compiled=compiled)
        runs.append(chip.simulate(Q0, (0.0, 0.0, 0.0), 0.3, lambda t, q, qd: np.array([0.4, -0.3, 0.2, -0.1]),
                                  log_every=1))
    a, b = runs
    for name in ("t", "q", "qd", "u", "v", "w", "f", "modes", "work", "dissipation"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name
    assert a.events == b.events
    assert np.any(a.modes == 0) and np.any(np.abs(a.modes) == 1)  # stick and slip both met
