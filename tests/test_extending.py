"""The examples of docs/extending.md run as written."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from forcecontrol.control.base import registered_controllers
from forcecontrol.control.signals import Observation, Reference
from forcecontrol.robots import chiaverini_2link

DOC = Path(__file__).resolve().parents[1] / "docs" / "extending.md"


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)


def test_the_controller_example_registers_and_computes_its_law() -> None:
    code = _python_blocks()[0].replace("from .", "from forcecontrol.control.").replace("from ..", "from forcecontrol.")
    code = code.replace("from forcecontrol.control..", "from forcecontrol.")
    namespace: dict = {"__name__": "forcecontrol.control.my_law"}
    exec(compile(code, str(DOC), "exec"), namespace)
    cls = namespace["MyForceLaw"]
    assert registered_controllers()["MyForceLaw"] is cls
    arm = chiaverini_2link()
    ctrl = cls(arm, "tip", K_f=2.0)
    q, qd = np.array([-0.6, 1.6]), np.zeros(2)
    f = np.array([3.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    obs = Observation(t=0.0, q=q, qd=qd, wrenches={"ft": f})
    h_d = np.array([10.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    tau = ctrl.step(0.0, obs, Reference(h_d=h_d))
    st = arm.state(q, qd, ("tip",))
    expected = st.frames["tip"].J[:3].T @ (2.0 * (h_d[:3] - f[:3])) + st.g
    assert np.allclose(tau, expected, rtol=1e-12, atol=1e-12)

