"""Table 1 of Ohkami et al. 1996 against the time-domain simulation of the same 1-link
contact: a sine surface motion at three frequencies, amplitude and phase within 2 %."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.analysis.disturbance import OHKAMI_TESTBED as TB, disturbance_transfer_function
from forcecontrol.control import ExplicitForceControl
from forcecontrol.environments import LinearSpring, PlaneContact
from forcecontrol.profiles import Sine
from forcecontrol.robots import LinearAxis
from forcecontrol.sim import ActuatorSpec, ForceSensorSpec, Plant, ReferenceGenerator, ReferencePlan, SimulationSetup, simulate

F_D, A = 20.0, 5e-5  # preload [N] and a 0.05 mm surface motion: the contact stays closed (checked)


LOOPS = {"P": ("P", dict(K_f=2.0)), "PI": ("PI", dict(K_f=2.0, K_i=20.0)), "PD": ("PD", dict(K_f=2.0, K_d=5e-4)),
         "P, third order": ("P", dict(K_f=0.2, actuator_pole=TB.actuator_pole))}
#: every loop at 100 and 300 rad/s; the low frequencies (a run ten times longer at 10 rad/s)
#: are the scenario ohkami-bode's: its claims check every loop of Table 1 in simulation from
#: 20 to 2000 rad/s
CASES = [(name, omega) for omega in (100.0, 300.0) for name in LOOPS]


@pytest.mark.parametrize("name, omega", CASES, ids=[f"{omega:g}-{name}" for name, omega in CASES])
def test_simulated_response_is_the_transfer_function(name, omega):
    kind, gains = LOOPS[name]
    tf = disturbance_transfer_function(kind, J=TB.J, b=TB.b, k_e=TB.k_e, **gains)
    # D = A sin(ωt) toward the robot is a surface motion s = −D along the pushing direction
    wall = PlaneContact("wall", "tip", [1, 0, 0], [-F_D / TB.k_e, 0, 0], LinearSpring(TB.k_e), motion=Sine(-A, omega / (2 * np.pi)))
    law = {k: v for k, v in gains.items() if k != "actuator_pole"}
    ctrl = ExplicitForceControl(LinearAxis(TB.J, TB.b), "tip", normal=[1, 0, 0], **law)
    # the third-order model's actuator pole a is a first-order lag of time constant 1/a
    actuators = ActuatorSpec(lag_time_constant=1.0 / gains["actuator_pole"]) if "actuator_pole" in gains else ActuatorSpec()
    period = 2 * np.pi / omega
    cycles = max(3, int(np.ceil(0.5 / period)))
    settle = 2.0 if kind == "PI" else 1.0  # the PI's slow pole, near −K_i/(1 + K_f)
    r = simulate(SimulationSetup(plant=Plant(LinearAxis(TB.J, TB.b), [wall]), controller=ctrl, q0=[0.0],
                                 duration=settle + 2 * cycles * period, control_rate_hz=10_000.0,
                                 reference=ReferenceGenerator(ReferencePlan(wrench_origin=(F_D, 0, 0, 0, 0, 0))),
                                 force_sensors=[ForceSensorSpec("ft", "tip")], actuators=actuators))
    sel = r.t >= r.t[-1] - cycles * period
    t, f = r.t[sel], r["h_true_wall"][sel, 0]
    coef = np.linalg.lstsq(np.column_stack([np.sin(omega * t), np.cos(omega * t), np.ones_like(t)]), f, rcond=None)[0]
    measured = (coef[0] + 1j * coef[1]) / A  # A|G| sin(ωt + φ): sine part |G| cos φ, cosine part |G| sin φ
    G = complex(tf(1j * omega))
    assert f.min() > 0.0, "the contact stayed closed: the linear analysis applies"
    assert abs(measured - G) <= 0.02 * abs(G)  # amplitude and phase (in radians) within 2 %
