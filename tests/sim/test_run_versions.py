"""A run's metadata["versions"]: the libraries' own version strings, read without importing
a library that is not imported yet."""

from __future__ import annotations

import subprocess
import sys

CODE = """
import sys
from forcecontrol.sim.simulate import _versions
before = {m: m in sys.modules for m in ("control", "pinocchio", "scipy")}
v = _versions()
after = {m: m in sys.modules for m in ("control", "pinocchio", "scipy")}
import control, pinocchio, scipy, numpy, forcecontrol
assert v == {"forcecontrol": forcecontrol.__version__, "numpy": numpy.__version__, "scipy": scipy.__version__,
             "pinocchio": pinocchio.__version__, "control": control.__version__}, v
assert after == before, (before, after)
print(before["control"])
"""


def test_the_versions_are_the_modules_own_and_import_nothing():
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False"]  # python-control is not imported by the simulator: read from its metadata


def test_the_versions_of_imported_modules_are_their_own():
    import control
    import pinocchio

    from forcecontrol.sim.simulate import _versions

    v = _versions()
    assert v["control"] == control.__version__ and v["pinocchio"] == pinocchio.__version__
