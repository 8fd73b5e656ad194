"""A compiled closed loop's Result against the reference loop's (tests of sim.axis_loop and
sim.planar_loop)."""

from __future__ import annotations

import numpy as np

from forcecontrol.control.safety import SafetyLayer

#: a column of a compiled loop against the reference loop's, relative to its scale
RTOL = 1e-9


def assert_same_result(fast, ref, simulator: str, scales: dict | None = None) -> None:
    """Every column of ``fast`` within RTOL of ``ref``'s, relative to its scale (its largest
    value, or ``scales[name]`` for a column whose values are themselves round-off), the units
    and labels the same; the metadata equal but ``fast``'s ``simulator`` (``simulator``), the
    joint speeds' largest values and the joint stops' deepest excursions, read off the q̇
    and q columns held above (to RTOL)."""
    assert fast is not None
    assert list(fast.columns) == list(ref.columns)
    np.testing.assert_array_equal(fast.t, ref.t)
    for name, col in ref.columns.items():
        other = fast.columns[name]
        assert (other.unit, other.labels) == (col.unit, col.labels), name
        scale = max(float(np.max(np.abs(col.values))), (scales or {}).get(name, 1e-12))
        err = float(np.max(np.abs(other.values - col.values)))
        assert err <= RTOL * scale, f"{name}: max |compiled − reference| = {err:.3g}, scale {scale:.3g}"
    meta, meta_ref = dict(fast.metadata), dict(ref.metadata)
    assert meta.pop("simulator") == simulator
    assert "simulator" not in meta_ref
    speeds, speeds_ref = meta.pop("joint_speeds"), meta_ref.pop("joint_speeds")
    limits, limits_ref = dict(meta.pop("joint_limits")), dict(meta_ref.pop("joint_limits"))
    assert meta == meta_ref
    assert {k: v for k, v in speeds.items() if k != "max_speed"} == \
        {k: v for k, v in speeds_ref.items() if k != "max_speed"}
    np.testing.assert_allclose(speeds["max_speed"], speeds_ref["max_speed"], rtol=RTOL)
    # the stops' deepest excursion is read off q (to round-off); the counts are equal
    excursion, excursion_ref = limits.pop("max_excursion"), limits_ref.pop("max_excursion")
    assert limits == limits_ref
    np.testing.assert_allclose(excursion, excursion_ref, rtol=RTOL, atol=RTOL * 1e-3)


class HalvingSafetyLayer(SafetyLayer):
    """A safety layer of a user's own, whose limit() halves the command: a compiled loop,
    which runs the plain layer's screen and limits, must not carry it."""

    def limit(self, t, tau, who="controller"):
        return super().limit(t, 0.5 * tau, who)
