"""The batched simulator against the scalar one: each variant's Result, metadata and claims
equal to the scalar run of the same scenario; the noise streams, the linear responses and
the batch plan's refusals."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import control as ct

from forcecontrol.control.safety import SafetyLayer
from forcecontrol.scenarios.base import get_scenario
from forcecontrol.scenarios.overrides import apply_overrides
from forcecontrol.sim import simulate
from forcecontrol.robots.compiled import AVAILABLE
from forcecontrol.sim.batched import (
    COMPILED_LOOP,
    NotBatchable,
    compiled_run,
    batch_claims,
    expm_stack,
    linear_responses,
    plan_batches,
    prepared_setup,
    simulate_batched,
)

#: equality of a batched column with the scalar one, relative to the column's largest value
RTOL = 1e-9
SHORT = {"sim.duration": 0.6, "approach_time_s": 0.2}  # contact from about 0.15 s
POINTS = [
    {"controller.K_Pp": 500.0, "surface.stiffness": 10_000.0, "seed": 0},
    {"controller.K_Pp": 1500.0, "surface.stiffness": 10_000.0, "seed": 7, "ft_bias_N": 0.3,
     "model_mass_scale": 1.2},
    {"controller.K_Pp": 1000.0, "controller.K_Dp": 100.0, "surface.stiffness": 40_000.0, "surface.damping": 60.0,
     "seed": 3, "desired_force_N": 20.0, "ft_noise_std_N": 0.2},
]


def _scenarios(points):
    base = get_scenario("demo-impedance-planar")
    return [apply_overrides(base, {**SHORT, **p}) for p in points]


def _assert_equal_results(batched, scalar):
    assert list(batched.columns) == list(scalar.columns)
    np.testing.assert_array_equal(batched.t, scalar.t)
    for name, col in scalar.columns.items():
        other = batched.columns[name]
        assert (other.unit, other.labels) == (col.unit, col.labels), name
        scale = max(float(np.max(np.abs(col.values))), 1e-12)
        err = float(np.max(np.abs(other.values - col.values)))
        assert err <= RTOL * scale, f"{name}: max |batched − scalar| = {err:.3g}, scale {scale:.3g}"
    # the metadata equal, but the joint speeds' record, read off the q̇ column held to RTOL above
    speeds, speeds_ref = batched.metadata["joint_speeds"], scalar.metadata["joint_speeds"]
    assert {k: v for k, v in batched.metadata.items() if k != "joint_speeds"} == \
        {k: v for k, v in scalar.metadata.items() if k != "joint_speeds"}
    assert {k: v for k, v in speeds.items() if k != "max_speed"} == {k: v for k, v in speeds_ref.items() if k != "max_speed"}
    np.testing.assert_allclose(speeds["max_speed"], speeds_ref["max_speed"], rtol=RTOL, atol=1e-12)
    assert batched.stop is None and scalar.stop is None


@pytest.fixture(scope="module")
def runs():
    scenarios = _scenarios(POINTS)
    plan = plan_batches(scenarios, POINTS)
    assert plan.batched, plan.reason
    batched = {}
    for batch in plan.batches:
        variants = [plan.variants[i] for i in batch]
        out = simulate_batched(variants)
        assert out.escaped == {}
        claims, why = batch_claims(variants, out.results)
        assert why is None
        for i, res, cl in zip(batch, out.results, claims):
            batched[i] = (res, cl)
    scalar = {i: sc.simulate(compiled_loop=False) for i, sc in enumerate(scenarios)}
    return scenarios, plan, batched, scalar


def test_variants_of_different_substeps_share_a_batch(runs):
    """The stiffer surface of point 2 needs more physics steps; each variant takes its own
    (and equals its scalar run: below)."""
    _, plan, _, scalar = runs
    assert plan.batches == [[0, 1, 2]]
    substeps = {i: scalar[i].metadata["substeps"] for i in scalar}
    assert substeps[0] == substeps[1] < substeps[2]


@pytest.mark.parametrize("index", range(len(POINTS)))
def test_each_variant_equals_its_scalar_run(runs, index):
    scenarios, _, batched, scalar = runs
    res, claims = batched[index]
    _assert_equal_results(res, scalar[index])
    own = scenarios[index].claims(scalar[index], {})
    assert [c.as_dict() for c in claims] == [c.as_dict() for c in own]
    mine = res.metrics()
    assert mine.keys() == scalar[index].metrics().keys()
    for key, value in scalar[index].metrics().items():
        if value is None or isinstance(value, (str, bool)):
            assert mine[key] == value, key
        else:
            assert mine[key] == pytest.approx(value, rel=RTOL, abs=1e-12), key


@pytest.mark.parametrize("compiled", [False, True] if AVAILABLE else [False])
def test_the_clipping_of_the_safety_layer_is_the_scalar_one(compiled):
    """Effort and rate limits low enough to clip, and a sensor delay of 3 samples: the
    clipped commands, the counts logged each step and the safety report equal the scalar
    run's, on the array loop and on the compiled one."""
    points = [{"seed": 1, "ft_delay_s": 0.003}, {"seed": 2, "controller.K_Pp": 1500.0, "ft_delay_s": 0.003}]
    scenarios = _scenarios(points)
    plan = plan_batches(scenarios, points)
    variants = [plan.variants[i] for i in plan.batches[0]]
    assert len(variants) == 2 and variants[0].setup.force_sensors[0].delay_samples == 3
    for v in variants:
        v.setup.controller.safety = SafetyLayer(effort_limits=1.0, rate_limits=50.0)
    out = simulate_batched(variants, compiled=compiled)
    assert out.escaped == {}
    for sc, res in zip(scenarios, out.results):
        setup = prepared_setup(sc)
        setup.controller.safety = SafetyLayer(effort_limits=1.0, rate_limits=50.0)
        ref = simulate(setup)
        assert ref.metadata["safety"]["clipped_effort"][0] > 0 and ref.metadata["safety"]["clipped_rate"][0] > 0
        _assert_equal_results(res, ref)


@pytest.mark.parametrize("compiled", [False, True] if AVAILABLE else [False])
def test_a_variant_the_sensor_guard_rejects_leaves_the_batch(compiled):
    points = [{"seed": 1}, {"seed": 2, "desired_force_N": 60.0}]
    scenarios = _scenarios(points)
    plan = plan_batches(scenarios, points)
    variants = [plan.variants[i] for i in plan.batches[0]]
    for v in variants:  # readings beyond 55 N are implausible to this guard (the 10 N run peaks at 40 N at impact)
        v.setup.controller.safety = SafetyLayer(sensor_range=(55.0, 400.0), force_limit=1e4)
    out = simulate_batched(variants, compiled=compiled)
    assert list(out.escaped) == [1] and out.results[0] is not None and out.results[1] is None
    t, reason = out.escaped[1]
    assert "sensor guard" in reason and 0.0 < t < 0.6
    # the scalar run of the same set-up meets the guard's rejection at that instant
    setup = prepared_setup(scenarios[1])
    setup.controller.safety = SafetyLayer(sensor_range=(55.0, 400.0), force_limit=1e4)
    ref = simulate(setup)
    first = int(np.flatnonzero(ref.columns["ctrl.safety.rejected"].values[:, 0] > 0)[0])
    assert ref.t[first] == pytest.approx(t, abs=1e-12)


@pytest.mark.skipif(not AVAILABLE, reason="numba (forcecontrol[fast]) is not installed")
def test_the_compiled_loop_is_the_array_loop(runs):
    """The compiled loop (numba, per variant in scalar floats) against the array loop on the
    batch of POINTS (different substeps, a bias, noise, a mass error): every column to 1e-12
    of its scale, the metadata equal."""
    scenarios, plan, _, _ = runs
    variants = [plan.variants[i] for i in plan.batches[0]]
    arrays = simulate_batched(variants, compiled=False)
    kernel = simulate_batched(variants, compiled=True)
    assert arrays.escaped == kernel.escaped == {}
    for a, k in zip(arrays.results, kernel.results):
        assert a.metadata == k.metadata
        for name, col in a.columns.items():
            scale = max(float(np.max(np.abs(col.values))), 1e-12)
            assert float(np.max(np.abs(k.columns[name].values - col.values))) <= 1e-12 * scale, name


@pytest.mark.skipif(not AVAILABLE, reason="numba (forcecontrol[fast]) is not installed")
def test_a_scenario_run_takes_the_compiled_loop_where_it_applies(runs):
    """Scenario.simulate of a batched structure runs the compiled loop and says so; its Result
    is the reference loop's; a structure it does not carry (RK4) runs the reference loop; a
    run that leaves the model is left to the reference loop (compiled_run gives None)."""
    scenarios, _, _, scalar = runs
    fast = scenarios[0].simulate()
    assert fast.metadata.pop("simulator") == COMPILED_LOOP
    _assert_equal_results(fast, scalar[0])
    rk4 = apply_overrides(scenarios[0], {"sim.integrator": "rk4"})
    assert "simulator" not in rk4.simulate().metadata
    # a run the sensor guard would hold (readings beyond 55 N rejected) leaves the compiled loop
    strong = apply_overrides(scenarios[0], {"desired_force_N": 60.0})
    setup = prepared_setup(strong)
    setup.controller.safety = SafetyLayer(sensor_range=(55.0, 400.0), force_limit=1e4)
    assert compiled_run(strong, setup) is None
    assert compiled_run(strong, prepared_setup(strong)) is not None


def test_the_noise_of_a_run_is_its_sensor_streams():
    """Six normals a control step drawn at once are the sensor's step-by-step draws."""
    seeds = np.random.SeedSequence(5).spawn(2)
    at_once = np.random.default_rng(seeds[1]).normal(0.0, 1.0, (50, 6))
    rng = np.random.default_rng(np.random.SeedSequence(5).spawn(2)[1])
    np.testing.assert_array_equal(at_once, np.array([rng.normal(0.0, 1.0, 6) for _ in range(50)]))


def test_expm_stack_is_scipys_expm():
    A = np.random.default_rng(1).normal(size=(20, 4, 4)) * np.array([1.0, 3.0, 0.01, 10.0])[:, None]
    ref = np.array([scipy.linalg.expm(a) for a in A])
    np.testing.assert_allclose(expm_stack(A), ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref)))


def test_linear_responses_are_python_controls():
    t = np.arange(400) * 1e-3
    rng = np.random.default_rng(2)
    K_M, K_D, K_P = np.array([1.0, 2.0]), np.array([150.0, 40.0]), np.array([1000.0, 3000.0])
    U = np.cumsum(rng.normal(size=(2, t.size)), axis=1)
    e0 = np.array([0.01, -0.02])
    got = linear_responses(t, K_M, K_D, K_P, U, e0)
    for b in range(2):
        sys = ct.ss([[0.0, 1.0], [-K_P[b] / K_M[b], -K_D[b] / K_M[b]]], [[0.0], [1.0 / K_M[b]]], [[1.0, 0.0]], 0.0)
        ref = ct.forced_response(sys, T=t, U=U[b], X0=[e0[b], 0.0]).outputs
        np.testing.assert_allclose(got[b], ref, rtol=0.0, atol=1e-12 * np.max(np.abs(ref)))


def test_a_structural_field_that_varies_forces_the_scalar_path():
    points = [{"sim.duration": 0.6}, {"sim.duration": 0.7}]
    plan = plan_batches(_scenarios(points), points)
    assert not plan.batched and "sim.duration" in plan.reason
    assert plan.describe().startswith("scalar (sim.duration varies")


def test_what_the_batched_structure_lacks_is_named():
    sc = apply_overrides(get_scenario("demo-impedance-planar"), {"sim.integrator": "rk4"})
    with pytest.raises(NotBatchable, match="semi-implicit Euler"):
        sc.batched_variant()
    plan = plan_batches([sc])
    assert not plan.batched and "point 0" in plan.reason
    panda = get_scenario("demo-impedance-panda")
    assert plan_batches([panda]).reason == "demo-impedance-panda has no batched simulator"


@pytest.mark.skipif(not AVAILABLE, reason="numba (forcecontrol[fast]) is not installed")
def test_a_singular_two_by_two_solve_gives_what_the_array_path_gives():
    """The compiled loop's 2×2 solve divides as numpy does: a singular matrix gives a
    non-finite α (whose torque then leaves the batch, as on the array path), not a Python
    ZeroDivisionError out of the kernel."""
    from forcecontrol.sim import _batched_kernel as kern
    from forcecontrol.sim.batched import _solve2 as array_solve2

    with np.errstate(all="ignore"):
        want = array_solve2(np.array([1.0]), np.array([2.0]), np.array([0.5]), np.array([1.0]), np.array([1.0]),
                            np.array([3.0]))
    got = kern._solve2(1.0, 2.0, 0.5, 1.0, 1.0, 3.0)
    assert not np.isfinite(got[0]) and not np.isfinite(got[1])
    assert [np.isnan(x) for x in got] == [bool(np.isnan(x[0])) for x in want]
    assert kern._solve2(2.0, 0.0, 0.0, 4.0, 2.0, 2.0) == (1.0, 0.5)
