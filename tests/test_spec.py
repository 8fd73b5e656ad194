"""A user's spec: bounds parsed from text, checked as claims on a run's metrics."""

from __future__ import annotations

import pytest

from forcecontrol.errors import ConfigError
from forcecontrol.spec import SPEC_METRICS, Spec, parse_bound


def test_bounds_are_read_from_their_text() -> None:
    assert parse_bound("force_overshoot", "< 0.10").upper == 0.10
    assert parse_bound("peak_force_N", "<=25").upper == 25.0
    assert parse_bound("final_force_N", ">= 9").lower == 9.0
    b = parse_bound("final_force_N", "9.8..10.2")
    assert (b.lower, b.upper) == (9.8, 10.2)


@pytest.mark.parametrize("metric, text, field", [
    ("overshoot", "< 0.1", "spec.overshoot: unknown metric"),
    ("force_overshoot", "0.1", "expected a bound"),
    ("force_overshoot", "< abc", "expected a bound"),
    ("force_overshoot", "< inf", "finite"),
    ("final_force_N", "10.2..9.8", "low <= high"),
])
def test_a_bad_bound_names_the_metric_and_what_was_given(metric: str, text: str, field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        parse_bound(metric, text)


def test_each_bound_is_a_claim_that_holds_or_fails_on_the_metrics() -> None:
    spec = Spec.parse({"force_overshoot": "< 0.1", "steady_state_error_N": "< 0.2", "final_force_N": "9.8..10.2",
                       "settling_time_s": "< 0.5"})
    metrics = {"force_overshoot": 0.3, "force_steady_state_error_N": -0.1, "force_final_N": 10.1}
    status = {c.name: c.status for c in spec.claims(metrics)}
    assert status == {"spec: force_overshoot < 0.1": "fails",
                      "spec: steady_state_error_N < 0.2": "reproduced",  # |−0.1| ≤ 0.2
                      "spec: final_force_N 9.8..10.2": "reproduced",
                      "spec: settling_time_s < 0.5": "fails"}  # a run that has no settling time fails
    assert spec.claims({"force_final_N": 10.5})[2].status == "fails"  # above the range


def test_a_run_that_never_touched_fails_every_bound_even_upper_bounds_on_the_force() -> None:
    """No first contact: the peak (0 N), the final force and the errors are free space's, so
    an upper bound on them would hold on a missed surface; each fails instead, saying so."""
    spec = Spec.parse({"peak_force_N": "< 20", "steady_state_error_N": "< 12", "settling_time_s": "< 1"})
    free = {"first_contact_s": None, "peak_force_N": 0.0, "force_steady_state_error_N": -10.0, "force_final_N": 0.0}
    claims = spec.claims(free)
    assert [c.status for c in claims] == ["fails"] * 3
    assert all("the run never touched" in c.value["missing"] for c in claims)
    touched = dict(free, first_contact_s=0.4, peak_force_N=12.0, force_steady_state_error_N=0.1)
    assert [c.status for c in spec.claims(touched)][:2] == ["reproduced", "reproduced"]


def test_every_spec_metric_is_one_the_standard_metrics_compute() -> None:
    import numpy as np

    from forcecontrol.analysis.metrics import standard_metrics
    from forcecontrol.sim.result import Column, Result

    t = np.arange(0.0, 2.0, 1e-3)
    h = np.zeros((t.size, 6))
    h[:, 2] = -np.where(t < 0.5, 0.0, 10.0 * (1.0 - np.exp(-(t - 0.5) / 0.05)))
    p = np.zeros((t.size, 3))
    labels6, labels3 = tuple("abcdef"), tuple("xyz")
    run = Result(t=t, columns={"h_true_c": Column(h, "N", labels6), "p_tool": Column(p, "m", labels3),
                               "p_d": Column(p, "m", labels3)},
                 metadata={"primary": {"contact": "c", "normal": [0, 0, -1], "frame": "tool", "desired_force_N": 10.0}})
    keys = set(standard_metrics(run))
    for name, (key, *_rest) in SPEC_METRICS.items():
        assert key in keys, name


def test_the_users_bound_is_reported_as_written() -> None:
    spec = Spec.parse({"force_overshoot": "< 0.10"})
    assert spec.claims({"force_overshoot": 0.05})[0].name == "spec: force_overshoot < 0.10"
