"""Every paper scenario's controller gains are fields: recorded in the run's parameters
(``Scenario.as_data``, which summary.json writes) at the values the scenario has always
built, and an override by dotted path reaches the controller that ``build()`` makes (where a
gain follows from fields by the scenario's design rule, by that rule)."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.errors import ConfigError
from forcecontrol.scenarios.base import get_scenario
from forcecontrol.scenarios.overrides import apply_overrides


def _diag(M) -> np.ndarray:
    return np.diag(np.atleast_2d(M))


#: scenario → {gain field: the value its set-up was designed with (the setup modules' comments)}
DEFAULTS = {
    "chiaverini-equilibrium": {"M_d": 1.0, "K_p": 2500.0, "K_v": 100.0, "K_f": 3.0, "K_i": 50.0},
    "murphey-actuator-array": {"K": 10.0, "rate": 1.0, "max_speed": 5.0, "estimator_gain": 0.5,
                               "estimator_k_e": 0.5, "estimator_E_0": 1e-4},
    "ohkami-bode": {"K_f": 2.0, "K_i": 20.0, "K_d": 5e-4},
    "ohkami-2link-lqr": {"Q_y": 10.0, "Q_lambda": 1.0, "Q_z": 1e4, "R": 1.0},
    "ohkami-nonlinear-feedback": {"K_p": 0.3, "K_i": 2.0},
    "ohkami-experiment": {"K_f": 0.2, "K_i": 0.05},
    "park-khatib-static": {"K_2": 20.0, "settling_time_s": 0.23, "damping_ratio": 1.0, "Q": 1e-3, "P0": 1e-3,
                           "noise_variance_min": 1e-6, "orientation_K_P": 100.0, "orientation_K_D": 20.0,
                           "posture_K_q": 100.0},
    "siciliano-compliance": {"K_Pp": [800.0, 900.0, 1000.0], "K_Po": [4.0, 5.0, 6.0], "K_D": 5.0},
    "siciliano-impedance": {"K_M": [2.0] * 3, "K_D": [120.0, 140.0, 160.0], "K_P": [1000.0, 1500.0, 2000.0],
                            "inner_stiffness": 2500.0, "inner_damping": 100.0},
    "siciliano-euler-vs-quaternion": {"M_p": 2.0, "D_p": 200.0, "K_p": 2000.0, "M_o": 0.05, "D_o": 0.6, "K_o": 2.0,
                                      "inner_stiffness": 2500.0, "inner_damping": 100.0, "null_stiffness": 10.0,
                                      "null_damping": 5.0},
    "siciliano-force-regulation": {"loop_rate": 10.0, "static_K_Pp": 2000.0, "static_K_Po": 20.0,
                                   "static_K_D": [30.0] * 4 + [3.0] * 3, "inner_stiffness": 400.0,
                                   "inner_damping": 40.0, "null_stiffness": 10.0, "null_damping": 5.0},
    "siciliano-parallel": {"K_Pp": 400.0, "K_Dp": 40.0, "K_Po": 400.0, "K_Do": 40.0, "compliant_pole": 50.0,
                           "static_K_Pp": 2000.0, "static_K_Po": 40.0, "static_K_D": [30.0] * 4 + [3.0] * 3,
                           "null_stiffness": 10.0, "null_damping": 5.0},
    "siciliano-comparison": {"K_P": 1000.0, "loop_rate": 10.0, "inner_stiffness": 400.0, "inner_damping": 40.0,
                             "compliant_pole": 50.0, "proportional_time_s": 0.0, "force_regulation_K_Io": 1.0,
                             "impedance_K_Mp": 2.0, "impedance_K_Dp": 200.0, "impedance_K_Mo": 0.2,
                             "impedance_K_Do": 8.0, "K_Po": 40.0, "compliance_K_D": [30.0] * 4 + [3.0] * 3,
                             "null_stiffness": 10.0, "null_damping": 5.0},
}


@pytest.mark.parametrize("name", sorted(DEFAULTS))
def test_the_gains_are_in_the_parameters_at_their_design_values(name):
    data = get_scenario(name).as_data()
    for gain, value in DEFAULTS[name].items():
        assert data[gain] == value, f"{name}: {gain}"


#: (scenario, overrides, the built controller → the gain it holds, the value expected)
REACHES_THE_CONTROLLER = [
    ("chiaverini-equilibrium", {"K_f": 4.0}, lambda c: _diag(c.K_f), [4.0] * 2),
    ("ohkami-nonlinear-feedback", {"K_p": 0.5}, lambda c: np.ravel(c.K_p), [0.5]),
    ("siciliano-parallel", {"K_Pp": 300.0}, lambda c: _diag(c.K_Pp), [300.0] * 3),
    # K_Ap = K_Vp / compliant_pole, K_Vp = k / loop_rate = 1000 N s/m
    ("siciliano-parallel", {"compliant_pole": 25.0}, lambda c: _diag(np.linalg.inv(c.K_Ap_inv)), [40.0] * 3),
    ("siciliano-parallel", {"null_stiffness": 3.0}, lambda c: c.null_stiffness, 3.0),
    ("siciliano-force-regulation", {"static_K_Pp": 1000.0}, lambda c: _diag(c.K_Pp), [1000.0] * 3),
    ("siciliano-force-regulation", {"static_K_D": [20.0] * 7}, lambda c: _diag(c.K_D), [20.0] * 7),
    # the impedance's K_D = diag(K_Dp, K_Do), 6 × 6
    ("siciliano-comparison", {"scheme": "impedance", "impedance_K_Dp": 150.0}, lambda c: _diag(c.K_D),
     [150.0] * 3 + [8.0] * 3),
    ("siciliano-comparison", {"inner_damping": 30.0}, lambda c: _diag(c.K_Dp), [30.0] * 3),
    # K_Vp = k̂ / loop_rate = 8000 / 20
    ("siciliano-comparison", {"loop_rate": 20.0}, lambda c: _diag(c.K_Vp), [400.0] * 3),
    ("siciliano-comparison", {"scheme": "compliance", "compliance_K_D": [10.0] * 7}, lambda c: _diag(c.K_D), [10.0] * 7),
    ("park-khatib-static", {"noise_variance_min": 1e-4}, lambda c: c.loops["table"].design.noise_variance_min, 1e-4),
]


@pytest.mark.parametrize("name, overrides, read, expected", REACHES_THE_CONTROLLER,
                         ids=[f"{n}:{','.join(o)}" for n, o, _, _ in REACHES_THE_CONTROLLER])
def test_an_override_reaches_the_controller(name, overrides, read, expected):
    sc = apply_overrides(get_scenario(name), overrides)
    assert {k: sc.as_data()[k] for k in overrides} == overrides
    np.testing.assert_allclose(read(sc.build().controller), expected, rtol=1e-12)


def test_the_euler_vs_quaternion_inner_loop_gains_reach_the_controller():
    base = get_scenario("siciliano-euler-vs-quaternion")
    stiff = apply_overrides(base, {"inner_stiffness": 1600.0, "inner_damping": 80.0})
    # the inner motion loop's K_Pp = K_Po and K_Dp = K_Do, in one 6 × 6 pair
    np.testing.assert_allclose(_diag(base.build().controller.K_P), [2500.0] * 6)
    np.testing.assert_allclose(_diag(stiff.build().controller.K_P), [1600.0] * 6)
    np.testing.assert_allclose(_diag(stiff.build().controller.K_D), [80.0] * 6)


@pytest.mark.parametrize("name, path, value, message", [
    ("siciliano-parallel", "compliant_pole", 0.0, "compliant_pole: expected a finite positive number"),
    ("siciliano-force-regulation", "static_K_D", [30.0] * 6, "static_K_D: expected a scalar, a diagonal of 7 entries"),
    ("siciliano-comparison", "null_damping", -1.0, "null_damping: expected a finite non-negative number"),
    ("siciliano-euler-vs-quaternion", "M_p", -2.0, "M_p: expected a finite positive number"),
    ("park-khatib-static", "noise_variance_min", 0.0, "noise_variance_min: expected a finite positive number"),
])
def test_a_bad_gain_is_a_config_error_naming_it(name, path, value, message):
    with pytest.raises(ConfigError, match=f"^{message}"):
        apply_overrides(get_scenario(name), {path: value})
