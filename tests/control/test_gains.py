"""Every controller's gain table (unit, meaning, default) and the physical tuning parameters
(damping ratios, force-loop bandwidth and crossover): tables complete and true to the
constructors, the closed forms, and the loops they give checked on the simulated loop or by
python-control."""

from __future__ import annotations

import inspect
import json
import math
from pathlib import Path

import control as ct
import numpy as np
import pytest
from click.testing import CliRunner

from forcecontrol.cli import main
from forcecontrol.control import (
    CATALOGUE,
    AdmittanceControl,
    DecoupledParallelControl,
    ForceRegulation,
    ImpedanceControl,
    InnerLoopImpedance,
    ParallelForcePosition,
    Reference,
    ResolvedAcceleration,
)
from forcecontrol.control.gains import PLUMBING, REQUIRED, constructor_keywords, damping_from_ratio, gain_table
from forcecontrol.environments import KelvinVoigt, PlaneContact
from forcecontrol.errors import ConfigError
from forcecontrol.robots import LinearAxis, chiaverini_2link, panda
from forcecontrol.sim import ForceSensorSpec, Plant, ReferenceGenerator, ReferencePlan, SimulationSetup, simulate

DOCS = Path(__file__).resolve().parents[2] / "docs" / "controllers.md"
AXIS_MASS = 2.0


def _axis() -> LinearAxis:
    return LinearAxis(AXIS_MASS, damping=0.0)


# -- the tables --------------------------------------------------------------------------
@pytest.mark.parametrize("name", list(CATALOGUE))
def test_every_keyword_has_an_entry_and_every_entry_is_a_keyword(name):
    cls = CATALOGUE[name]
    keywords = set(constructor_keywords(cls)) - set(PLUMBING)
    table = gain_table(cls)
    assert keywords == set(table), f"{name}: missing {keywords - set(table)}, extra {set(table) - keywords}"
    for klass in cls.__mro__:  # an entry declared on a class is a keyword of that class's constructor
        own = klass.__dict__.get("GAINS", {})
        assert set(own) <= set(constructor_keywords(klass)), f"{klass.__name__}: {set(own) - set(constructor_keywords(klass))}"
    for key, g in table.items():
        assert g.unit.strip() and g.meaning.strip(), f"{name}.{key}: empty unit or meaning"
        assert all(u.strip() for u in (g.modes or {}).values()), f"{name}.{key}: empty unit of a mode"
        assert set(g.sets) <= set(table), f"{name}.{key} sets {g.sets}, not keywords"


@pytest.mark.parametrize("name", list(CATALOGUE))
def test_the_docstring_names_every_gain_with_its_unit(name):
    cls = CATALOGUE[name]
    for key, g in gain_table(cls).items():
        assert f"\n{key} [{g.unit}] (" in cls.__doc__, f"{name}: {key} [{g.unit}] not in the docstring"


def test_the_units_that_were_unclear_are_the_laws():
    """The units each law gives: ImpedanceControl's K_Pp is a stiffness, ForceRegulation's
    an acceleration gain in the dynamic mode, the parallel scheme's eq. 76 a mass and a
    damping, the null-space posture gains joint accelerations."""
    assert gain_table(ImpedanceControl)["K_Pp"].unit == "N/m"
    assert dict(gain_table(ForceRegulation)["K_Pp"].modes or {}) == {"static": "N/m", "dynamic": "1/s²"}
    assert dict(gain_table(ForceRegulation)["K_Ip"].modes or {}) == {"static": "1/s", "dynamic": "1/(kg s)"}
    par = gain_table(ParallelForcePosition)
    assert dict(par["K_Pp"].modes or {}) == {"static": "N/m", "dynamic": "1/s²"}
    assert (par["K_Ap"].unit, par["K_Vp"].unit) == ("kg", "N s/m")
    assert (par["null_stiffness"].unit, par["null_damping"].unit) == ("1/s²", "1/s")


def test_list_json_gives_every_controllers_gains_with_the_constructors_defaults():
    r = CliRunner().invoke(main, ["list", "--json"], catch_exceptions=False)
    assert r.exit_code == 0
    out = json.loads(r.output, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    by_name = {c["name"]: c for c in out["controllers"]}
    assert set(by_name) == set(CATALOGUE)
    for name, entry in by_name.items():
        params = constructor_keywords(CATALOGUE[name])
        assert [g["name"] for g in entry["gains"]] == [k for k in params if k not in PLUMBING]
        for g in entry["gains"]:
            assert set(g) >= {"name", "unit", "meaning", "default"} and g["unit"] and g["meaning"]
            p = params[g["name"]]
            if p.default is inspect.Parameter.empty:
                assert g["default"] == REQUIRED
            elif p.default is not None and not isinstance(p.default, (tuple, list)):
                assert g["default"] == p.default, f"{name}.{g['name']}"
    imp = {g["name"]: g for g in by_name["ImpedanceControl"]["gains"]}
    assert imp["K_Mp"]["default"] == "required" and imp["K_Dp"]["default"] == "required unless damping_ratio_p"
    assert imp["K_Do"]["default"] == 1.0  # the fallback of a None that a damping ratio may set


def test_list_one_controller_prints_its_table_and_an_unknown_one_exits_2():
    r = CliRunner().invoke(main, ["list", "ParallelForcePosition"])
    assert r.exit_code == 0 and "K_Ap [kg], default 1.0" in r.output and "force_bandwidth [rad/s]" in r.output
    r = CliRunner().invoke(main, ["list", "NoSuchControl"])
    assert r.exit_code == 2 and "controller:" in r.output


@pytest.mark.parametrize("make, with_fallback", [
    (lambda **kw: ImpedanceControl(panda(), "panda_hand_tcp", K_Mp=1.0, K_Dp=50.0, K_Pp=500.0, **kw), {"K_Do": 1.0}),
    (lambda **kw: ResolvedAcceleration(panda(), "panda_hand_tcp", K_Pp=100.0, K_Dp=20.0, **kw), {"K_Do": 1.0}),
])
def test_a_reported_fallback_is_what_the_constructor_uses(make, with_fallback):
    np.testing.assert_array_equal(make().K_D, make(**with_fallback).K_D)


def test_the_page_of_gain_tables_is_current():
    from forcecontrol.control.gains import catalogue_markdown

    assert DOCS.read_text(encoding="utf-8") == catalogue_markdown(), (
        "docs/controllers.md is stale: regenerate it from the gain tables (see its first paragraph)")


# -- damping ratios ----------------------------------------------------------------------
def _modal_damping_ratios(M, D, K) -> np.ndarray:
    """ζ of each mode of M ë + D ė + K e = 0, from the eigenvalues λ of its state matrix
    (ζ = −Re λ / |λ|)."""
    n = len(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, D)]])
    lam = np.linalg.eigvals(A)
    return np.sort(-lam.real / np.abs(lam))


def test_damping_ratio_gives_two_zeta_root_mk_per_row():
    ctrl = ImpedanceControl(panda(), "panda_hand_tcp", K_Mp=[1.0, 2.0, 3.0], K_Pp=[400.0, 800.0, 1500.0],
                            damping_ratio_p=0.7, K_Mo=[0.1, 0.2, 0.3], K_Po=[10.0, 20.0, 30.0], damping_ratio_o=0.9,
                            orientation="ZYX")
    np.testing.assert_allclose(np.diag(ctrl.K_D)[:3], 2 * 0.7 * np.sqrt([400.0, 1600.0, 4500.0]), rtol=1e-12)
    np.testing.assert_allclose(np.diag(ctrl.K_D)[3:], 2 * 0.9 * np.sqrt([1.0, 4.0, 9.0]), rtol=1e-12)
    # the quaternion error ε = sin(θ/2) k: small-angle stiffness K_Po/2
    quat = ImpedanceControl(panda(), "panda_hand_tcp", K_Mp=1.0, K_Pp=400.0, damping_ratio_p=0.7, K_Mo=0.2,
                            K_Po=40.0, damping_ratio_o=0.9)
    np.testing.assert_allclose(np.diag(quat.K_D)[3:], 2 * 0.9 * math.sqrt(0.2 * 40.0 / 2), rtol=1e-12)
    motion = ResolvedAcceleration(panda(), "panda_hand_tcp", K_Pp=[100.0, 400.0, 900.0], damping_ratio_p=1.0)
    np.testing.assert_allclose(np.diag(motion.K_D)[:3], [20.0, 40.0, 60.0], rtol=1e-12)
    # the decoupled arm's free-motion loop M_d ë + K_v ė + K_p e = 0 on the planar task rows x, y
    par = DecoupledParallelControl(chiaverini_2link(), "tip", M_d=[1.0, 2.0, 3.0], K_p=[900.0, 200.0, 5.0],
                                   damping_ratio=0.8, K_i=10.0)
    np.testing.assert_allclose(par.K_v, np.diag(2 * 0.8 * np.sqrt([900.0, 400.0])), rtol=1e-12)


def test_damping_ratio_of_coupled_matrix_gains_damps_every_mode_alike():
    rng = np.random.default_rng(4)
    for _ in range(5):
        A, B = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
        M, K = A @ A.T + 0.5 * np.eye(3), 100.0 * (B @ B.T + 0.5 * np.eye(3))
        for zeta in (0.3, 0.7):
            D = damping_from_ratio(M, K, zeta)
            np.testing.assert_allclose(_modal_damping_ratios(M, D, K), zeta, rtol=1e-8)


def test_impedance_step_overshoot_is_that_of_its_damping_ratio():
    """1-DOF ImpedanceControl in free motion (f = 0) from rest 1 cm short of p_d: eq. 44 is
    K_M ë + K_D ė + K_P e = 0, whose step overshoot is exp(−πζ/√(1 − ζ²))."""
    zeta, K_M, K_P = 0.3, 1.5, 600.0
    ctrl = ImpedanceControl(_axis(), "tip", K_Mp=K_M, K_Pp=K_P, damping_ratio_p=zeta)
    plan = ReferencePlan(position_origin=(0.01, 0.0, 0.0))
    r = simulate(SimulationSetup(plant=Plant(_axis(), []), controller=ctrl, reference=ReferenceGenerator(plan),
                                 q0=np.zeros(1), duration=0.5, force_sensors=[ForceSensorSpec("ft", "tip")],
                                 control_rate_hz=2000.0))
    x = r["q"][:, 0]
    overshoot = x.max() / 0.01 - 1.0
    expected = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    assert overshoot == pytest.approx(expected, rel=0.03)
    t_peak = r.t[np.argmax(x)]
    assert t_peak == pytest.approx(math.pi / (math.sqrt(K_P / K_M) * math.sqrt(1 - zeta**2)), rel=0.03)


@pytest.mark.parametrize("kind", [InnerLoopImpedance, AdmittanceControl])
def test_compliant_frame_step_overshoot_is_that_of_its_damping_ratio(kind):
    """The compliant frame of eq. 49 under a force step f: M_p p̈_dc + D_p ṗ_dc + K_p p_dc = f,
    whose overshoot over f/K_p is exp(−πζ/√(1 − ζ²)) (the inner loop plays no part)."""
    zeta, M, K = 0.4, 2.0, 800.0
    ctrl = kind(_axis(), "tip", M_p=M, K_p=K, damping_ratio_p=zeta)
    c = ctrl.compliant
    ref = Reference(p_d=np.zeros(3))
    h = np.array([5.0, 0, 0, 0, 0, 0])
    dt, xs = 2e-4, []
    for k in range(int(0.6 / dt)):
        c.advance(k * dt, ref, h)
        xs.append(-c.p[0])  # p_dc = p_d − p_c = −p_c
    overshoot = max(xs) / (5.0 / K) - 1.0
    assert overshoot == pytest.approx(math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=0.02)


@pytest.mark.parametrize("make, names", [
    (lambda: ImpedanceControl(_axis(), "tip", K_Mp=1.0, K_Dp=20.0, K_Pp=100.0, damping_ratio_p=0.7),
     ("K_Dp", "damping_ratio_p")),
    (lambda: ResolvedAcceleration(_axis(), "tip", K_Pp=100.0, K_Do=2.0, damping_ratio_o=0.7), ("K_Do", "damping_ratio_o")),
    (lambda: InnerLoopImpedance(_axis(), "tip", M_p=1.0, D_p=20.0, K_p=100.0, damping_ratio_p=0.7),
     ("D_p", "damping_ratio_p")),
    (lambda: AdmittanceControl(_axis(), "tip", M_p=1.0, K_p=100.0, damping_ratio_p=0.7, D_o=1.0, damping_ratio_o=1.0),
     ("D_o", "damping_ratio_o")),
    (lambda: ParallelForcePosition(_axis(), "tip", K_Pp=400.0, K_Vp=10.0, force_bandwidth=20.0, stiffness_estimate=1e4),
     ("K_Vp", "force_bandwidth")),
    (lambda: ForceRegulation(_axis(), "tip", compensation="dynamic", K_Pp=400.0, K_Fp=0.0, K_Ip=0.1,
                             force_crossover=4.0, stiffness_estimate=1e4), ("K_Ip", "force_crossover")),
    (lambda: ImpedanceControl(_axis(), "tip", K_Mp=1.0, K_Pp=100.0), ("K_Dp", "damping_ratio_p")),
    (lambda: DecoupledParallelControl(chiaverini_2link(), "tip", M_d=1.0, K_p=100.0, K_v=20.0, damping_ratio=0.7,
                                      K_i=1.0), ("K_v", "damping_ratio")),
    (lambda: ParallelForcePosition(_axis(), "tip", compensation="static", K_Pp=400.0, force_bandwidth=20.0,
                                   stiffness_estimate=1e4), ("force_bandwidth", "static")),
    (lambda: ParallelForcePosition(_axis(), "tip", K_Pp=400.0, force_bandwidth=20.0), ("stiffness_estimate",)),
    (lambda: ParallelForcePosition(_axis(), "tip", K_Pp=400.0, force_damping_ratio=0.5), ("force_damping_ratio",)),
])
def test_a_gain_and_the_parameter_that_sets_it_are_not_both_given(make, names):
    with pytest.raises(ConfigError) as info:
        make()
    for name in names:
        assert name in str(info.value)


# -- force-loop bandwidth and crossover --------------------------------------------------
def _press(ctrl, k: float, f_d: float, duration: float, rate: float = 2000.0):
    """The axis at rest on an undamped spring wall at x = 0, the desired force f_d [N]
    from t = 0; ideal sensor."""
    wall = PlaneContact("wall", "tip", normal=[1, 0, 0], point=[0.0, 0, 0], law=KelvinVoigt(k, 0.0))
    plan = ReferencePlan(position_origin=(0.0, 0.0, 0.0), wrench_origin=(f_d, 0, 0, 0, 0, 0))
    return simulate(SimulationSetup(plant=Plant(_axis(), [wall]), controller=ctrl, reference=ReferenceGenerator(plan),
                                    q0=np.zeros(1), duration=duration, force_sensors=[ForceSensorSpec("ft", "tip")],
                                    control_rate_hz=rate))


def test_parallel_force_bandwidth_gives_the_second_order_force_loop():
    """f/f_d = k̂ / (K_Ap s² + K_Vp s + k̂): python-control's −3 dB frequency of it is ω_b, and
    the simulated force step overshoots by exp(−πζ_f/√(1 − ζ_f²)) at the peak time
    π/(ω_n √(1 − ζ_f²)), ω_n = √(k̂/K_Ap)."""
    k, omega_b, zeta = 1e4, 20.0, 0.5
    ctrl = ParallelForcePosition(_axis(), "tip", K_Pp=400.0, K_Dp=40.0, force_bandwidth=omega_b,
                                 force_damping_ratio=zeta, stiffness_estimate=k)
    K_Ap, K_Vp = 1.0 / ctrl.K_Ap_inv[0, 0], ctrl.K_Vp[0, 0]
    assert ct.bandwidth(ct.tf([k], [K_Ap, K_Vp, k])) == pytest.approx(omega_b, rel=1e-3)
    assert K_Vp / (2 * math.sqrt(k * K_Ap)) == pytest.approx(zeta, rel=1e-12)
    r = _press(ctrl, k, 10.0, 0.8)
    f = r["h_true_wall"][:, 0]
    assert f.max() / 10.0 - 1.0 == pytest.approx(math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=0.05)
    omega_n = math.sqrt(k / K_Ap)
    assert r.t[np.argmax(f)] == pytest.approx(math.pi / (omega_n * math.sqrt(1 - zeta**2)), rel=0.03)


def test_force_regulation_crossover_is_where_the_loop_gain_is_one():
    """The dynamic law's force loop L(s) = k̂ (K_Fp s + K_Ip) / (s (s² + K_Dp s + K_Pp)):
    python-control's gain crossover is ω_c, and the simulated force step follows
    python-control's step response of L/(1 + L)."""
    k, K_Pp, K_Dp, K_Fp, omega_c = 1e4, 400.0, 40.0, 2e-4, 4.0
    ctrl = ForceRegulation(_axis(), "tip", compensation="dynamic", K_Pp=K_Pp, K_Dp=K_Dp, K_Fp=K_Fp,
                           force_crossover=omega_c, stiffness_estimate=k)
    K_Ip = ctrl.K_Ip[0, 0]
    L = ct.tf([k * K_Fp, k * K_Ip], [1.0, K_Dp, K_Pp, 0.0])
    _, _, _, w_gain_crossover = ct.margin(L)
    assert w_gain_crossover == pytest.approx(omega_c, rel=1e-6)
    r = _press(ctrl, k, 10.0, 1.5)
    predicted = 10.0 * ct.step_response(ct.feedback(L, 1), T=r.t).outputs
    assert np.max(np.abs(r["h_true_wall"][:, 0] - predicted)) < 0.02 * 10.0


def test_task_gains_carry_units_and_take_the_damping_ratio_in_place_of_the_default_damping():
    import dataclasses

    from forcecontrol.task import TaskScenario, gains_class, with_overrides

    fields = {f.name: f for f in dataclasses.fields(gains_class("ImpedanceControl"))}
    assert fields["K_Dp"].metadata["unit"] == "N s/m" and fields["damping_ratio_p"].metadata["unit"] == "1"
    task = with_overrides(TaskScenario(), {"controller.gains.damping_ratio_p": 0.9})
    assert task.controller.gains.K_Dp is None
    K_M, K_P = task.controller.gains.K_Mp, task.controller.gains.K_Pp
    inner = task._inner_controller("panda_hand_tcp")
    np.testing.assert_allclose(np.diag(inner.K_D)[:3], 2 * 0.9 * math.sqrt(K_M * K_P), rtol=1e-12)
    with pytest.raises(ConfigError, match="K_Dp.*damping_ratio_p"):
        with_overrides(task, {"controller.gains.K_Dp": 300.0})
    # overrides apply one by one, each checked: the estimate first, then the bandwidth that needs it
    direct = with_overrides(TaskScenario(), {"controller.kind": "ParallelForcePosition",
                                             "controller.gains.stiffness_estimate": 1e4,
                                             "controller.gains.force_bandwidth": 20.0})
    assert direct.controller.gains.K_Ap is None and direct.controller.gains.K_Vp is None
