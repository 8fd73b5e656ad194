"""Park & Khatib 2005 scenarios on the PUMA 560 (§IV): each claim on a run, the settling-time
measure against a closed form, the fields validated, and the mismatch the AOB cannot hold."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from forcecontrol.errors import ConfigError, SimulationDiverged
from forcecontrol.scenarios.base import get_scenario, scenario_names
from forcecontrol.scenarios.overrides import apply_overrides
from forcecontrol.analysis.step_metrics import step_settling_time
from forcecontrol.scenarios.park_khatib import CONTACTS
from forcecontrol.sim import simulate

NAMES = ("park-khatib-static", "park-khatib-moving", "park-khatib-nullspace")


def _assert_claims(run):
    assert run.claims, "a scenario states claims"
    for c in run.claims:
        assert c.holds, f"{c.name}: {c.value} (expected {c.expected})"


def test_registered_with_the_papers_numbers():
    assert set(NAMES) <= set(scenario_names())
    sc = get_scenario("park-khatib-static")
    assert sc.sim.control_rate_hz == 500.0 and sc.delay_samples == 3 and sc.noise_window == 50
    assert sc.Q == 1e-3 and sc.P0 == 1e-3 and sc.settling_time_s == 0.23
    assert sc.stiffness_estimates_N_per_m == (6000.0, 6000.0, 3000.0)
    d = sc.design("board")
    assert d.k_s == 3000.0 and d.n_states == 6  # force, its rate, 3 delayed inputs, p (§IV-A)


def test_step_settling_time_against_a_first_order_closed_form():
    """f = f_1 − Δ e^{−(t − t_s)/τ}: it enters the 2 % band for good at τ ln 50."""
    tau, t_s = 0.05, 0.1
    t = np.arange(0.0, 1.0, 1e-4)
    f = np.where(t < t_s, 5.0, 15.0 - 10.0 * np.exp(-(t - t_s) / tau))
    assert step_settling_time(t, f, t_s, 5.0, 15.0) == pytest.approx(tau * np.log(50.0), abs=2e-4)
    assert step_settling_time(t, f, t_s, 5.0, 15.0, t_end=0.4) == pytest.approx(tau * np.log(50.0), abs=2e-4)
    assert step_settling_time(t, f, t_s, 5.0, 15.0, t_end=0.29) == float("inf")  # not yet settled at 0.29 s
    with pytest.raises(ConfigError, match="f_after"):
        step_settling_time(t, f, t_s, 5.0, 5.0)


def test_static_claims():
    """§IV-B: exact model at the designed 0.23 s (±10 %), decoupled; the paper's mismatches
    (1.5× stiffer contacts, 10 % heavier model, sample-variance R_k) settle later and disturb
    the held contacts, which recover."""
    run = get_scenario("park-khatib-static").run()
    _assert_claims(run)
    exact = run.claims[0].value["settling_time_s"]
    assert all(abs(v - 0.23) <= 0.023 for v in exact.values())
    assert set(run.companions) == {"exact", "exact, R_k from differences", "mismatched, R_k from differences"}


def test_moving_claims():
    """§IV-C: forces 5 → 15 N, joint 4 turns, the contacts slide with stiction."""
    sc = get_scenario("park-khatib-moving")
    run = sc.run()
    _assert_claims(run)
    assert run.claims[0].value["joint4_travel_rad"] > 0.1
    f = sc.forces(run.result)
    t = run.result.t
    assert all(abs(f[c][t < sc.step_at_s].mean() - 5.0) < 1.5 for c in CONTACTS)  # before the step: 5 N
    # the claims fail on plain state feedback, which loses contact before the turn already
    sf = replace(sc, loop="state-feedback")
    band, rejected = sf.claims(run.companions["state feedback"], {})
    assert not band.holds and not rejected.holds
    assert max(rejected.value["peak_error_over_the_100_ms_before_the_turn_N"].values()) > sc.band_N


_HELD_OUT = {"seed 1": {"seed": 1}, "seed 2": {"seed": 2}, "doubled friction": {"friction_mu_s": 0.6, "friction_mu_d": 0.4},
             "faster turn": {"turn_duration_s": 0.6}}
_REJECTION_FAILS = pytest.mark.xfail(strict=True, raises=AssertionError, reason=(
    "after the stop the table is 1.27 N off against 0.24 N before the turn: the stuck friction pre-load, read "
    "through the wrist split, moved from the board (1.81 N off before) to the table"))


@pytest.fixture(scope="module")
def held_out_claims():
    """The claims of park-khatib-moving (without the state-feedback companion) on other noise
    seeds, doubled friction and a turn 0.6 s long instead of 1 s: conditions the band rule
    was not read from (the scenario's docstring says what the rejection rule was read from)."""
    out = {}
    for label, overrides in _HELD_OUT.items():
        sc = apply_overrides(get_scenario("park-khatib-moving"), overrides)
        out[label] = {c.name: c for c in sc.claims(sc.simulate(), {})}
    return out


@pytest.mark.parametrize("label", list(_HELD_OUT))
def test_moving_friction_band_holds_on_conditions_it_was_not_read_from(held_out_claims, label):
    """The band rule, peak error ≤ μ_s f_d (the static friction force); the main run's peak
    is 0.42 of it."""
    c = held_out_claims[label]["the forces stay within the friction band through the motion"]
    assert c.holds, c.value


@pytest.mark.parametrize("label", [pytest.param(k, marks=_REJECTION_FAILS) if k == "doubled friction" else k
                                   for k in _HELD_OUT])
def test_moving_rejection_rule_on_other_conditions(held_out_claims, label):
    """The rejection rule: each force within the band before the turn, and its error over the
    last 100 ms at most its error over the 100 ms before the turn plus 2 % of f_d. It fails
    with doubled friction (xfail, strict)."""
    c = held_out_claims[label][
        "the motion-start disturbance is rejected: after the motion the forces are back at their level before it"]
    assert c.holds, c.value


def test_nullspace_claims():
    """§II-B: N_0ᵀ keeps the forces within 1 % during the null-space turn; the kinematic
    projector disturbs them by more than 10 %."""
    run = get_scenario("park-khatib-nullspace").run()
    _assert_claims(run)
    assert max(run.claims[0].value["peak_error_N"].values()) <= 0.15
    assert max(run.claims[1].value["kinematic"]["peak_error_N"].values()) >= 1.5


def test_the_nullspace_claim_fails_with_the_kinematic_projector():
    sc = apply_overrides(get_scenario("park-khatib-nullspace"), {"projector": "kinematic"})
    run = sc.run()
    assert not run.companions and not run.claims[0].holds


def test_three_times_stiffer_contacts_are_beyond_the_aob():
    """The estimate k̂_s is the AOB's plant gain: a contact three times stiffer triples the
    loop gain, beyond what the designed loop (3 samples of delay) tolerates. The run diverges
    (the simulation raises, naming the time and the quantity)."""
    sc = apply_overrides(get_scenario("park-khatib-static"),
                         {"stiffness_factor": (3.0, 3.0, 3.0)})
    with pytest.raises(SimulationDiverged):
        sc.simulate()


@pytest.mark.parametrize("field, value, match", [
    ("loop", "pid", "loop"),
    ("projector", "orthogonal", "projector"),
    ("noise_variance_from", "median", "noise_variance_from"),
    ("stiffness_factor", (1.0, -1.0, 1.0), "stiffness_factor"),
    ("stiffness_estimates_N_per_m", (6000.0, 6000.0), "stiffness_estimates_N_per_m"),
    ("delay_samples", 1.5, "delay_samples"),
    ("K_2", -1.0, "K_2"),
    ("settling_time_s", 0.005, "settling_time"),
    ("friction_mu_s", 0.1, "friction_mu_s"),
    ("step_force_N", 5.0, "step_force_N"),
    ("step_spacing_s", 0.2, "step_spacing_s"),
    ("sim.duration", 1.0, "sim.duration"),
    ("table_normal", (0.0, 0.0, 0.0), "table_normal"),
])
def test_static_fields_are_validated(field, value, match):
    overrides = {field: value}
    if field == "friction_mu_s":
        overrides["friction_mu_d"] = 0.2
    with pytest.raises(ConfigError, match=match):
        apply_overrides(get_scenario("park-khatib-static"), overrides)


def test_moving_fields_are_validated():
    with pytest.raises(ConfigError, match="turn_start_s"):
        apply_overrides(get_scenario("park-khatib-moving"), {"turn_start_s": 0.2})
    with pytest.raises(ConfigError, match="sim.duration"):
        apply_overrides(get_scenario("park-khatib-moving"), {"sim.duration": 1.5})
    with pytest.raises(ConfigError, match="sim.duration"):
        apply_overrides(get_scenario("park-khatib-moving"), {"sim.duration": 2.15})  # no room for the last 100 ms
    with pytest.raises(ConfigError, match="friction_mu_s: expected a static friction coefficient > 0"):
        replace(get_scenario("park-khatib-moving"), friction_mu_s=0.0, friction_mu_d=0.0)
    for name in ("park-khatib-moving", "park-khatib-nullspace"):
        with pytest.raises(ConfigError, match="turn_angle_rad"):
            apply_overrides(get_scenario(name), {"turn_angle_rad": 0.0})


def _late_bias_N(sc, torque_scale):
    """Mean force error [N] of each contact over the last 0.2 s of park-khatib-static's run with
    the joints delivering ``torque_scale`` × the commanded torque."""
    setup = sc.build()
    setup.actuators = replace(setup.actuators, torque_scale=torque_scale)
    r = simulate(setup)
    f, f_d = sc.forces(r), sc.set_points(r.t)
    late = r.t > r.t[-1] - 0.2
    return {c: float(np.mean(f[c][late] - f_d[c][late])) for c in CONTACTS}


def test_a_torque_scale_error_is_taken_to_zero_by_the_aob_and_not_by_plain_state_feedback():
    """Issue statement for the AOB (§III-A): a 20 % torque-scale error. On the robot it scales
    eq. 13's gravity and force feed-forward too, a constant disturbance on each contact's unit
    mass: the input-error state p absorbs it, plain state feedback (same poles, same estimator)
    is left 10–13 N off at 0.8 and diverges at 1.2. Exact model and stiffness otherwise; the
    paper's R_k."""
    exact = replace(get_scenario("park-khatib-static"), stiffness_factor=(1.0, 1.0, 1.0), model_inertia_scale=1.0)
    for s in (0.8, 1.2):
        bias = _late_bias_N(exact, s)
        assert max(abs(b) for b in bias.values()) < 0.02, (s, bias)  # sensor noise σ = 0.05 N
    plain = replace(exact, loop="state-feedback")
    assert min(abs(b) for b in _late_bias_N(plain, 0.8).values()) > 5.0
    with pytest.raises(SimulationDiverged):
        _late_bias_N(plain, 1.2)
