"""BoxContact: penetration and normal above faces, near edges and corners, inside; the wrench
against PlaneContact over a face; the LinearSpring force as the gradient of ½ k δ².

Truth: the distances written out by hand for an axis-aligned box, then the same points
carried through a rotation (a rotated box must give the rotated answer), Pythagoras for edges
and corners, PlaneContact for a face, central finite differences of the potential.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from forcecontrol.environments import BoxContact, Coulomb, HuntCrossley, KelvinVoigt, LinearSpring, PlaneContact
from forcecontrol.errors import ConfigError
from forcecontrol.robots.state import FrameState
from forcecontrol.spatial import rot_x, rot_z


def frame(p, v=(0.0, 0.0, 0.0)) -> FrameState:
    return FrameState(p=np.array(p, dtype=float), R=np.eye(3), J=np.zeros((6, 1)), Jdqd=np.zeros(6),
                      v=np.concatenate([np.asarray(v, float), np.zeros(3)]))


H = np.array([0.2, 0.1, 0.05])  # half extents [m]
C = np.array([0.4, -0.1, 0.3])  # centre [m]
RHO = 0.002
R_TILT = rot_z(0.4) @ rot_x(-0.3)


# (p_B in the box's frame, δ with ρ = RHO, n into the box in the box's frame), written by hand
CASES = [
    ((0.05, 0.02, 0.05 + 0.001), RHO - 0.001, (0, 0, -1)),            # above the top face, 1 mm off
    ((0.05, 0.02, 0.05 - 0.003), RHO + 0.003, (0, 0, -1)),            # 3 mm into the top face
    ((-0.2 - 0.0005, 0.0, 0.0), RHO - 0.0005, (1, 0, 0)),              # beside the −x face
    ((0.1, 0.1 + 0.001, 0.05 + 0.001), RHO - math.sqrt(2) * 0.001, (0, -1 / math.sqrt(2), -1 / math.sqrt(2))),  # edge
    ((0.2 + 0.0006, 0.1 + 0.0012, -0.05 - 0.0004), RHO - math.sqrt(0.0006**2 + 0.0012**2 + 0.0004**2),
     tuple(-np.array([0.0006, 0.0012, -0.0004]) / math.sqrt(0.0006**2 + 0.0012**2 + 0.0004**2))),  # corner
    ((0.199, 0.0, 0.0), RHO + 0.001, (-1, 0, 0)),                      # inside, nearest the +x face
    ((0.19, 0.098, 0.045), RHO + 0.002, (0, -1, 0)),                   # inside near an edge: y is nearest (2 mm < 5 mm, 10 mm)
    ((0.0, 0.0, -0.049), RHO + 0.001, (0, 0, 1)),                      # inside, the bottom face
]


@pytest.mark.parametrize("R", [np.eye(3), R_TILT], ids=["aligned", "rotated"])
@pytest.mark.parametrize("p_B, delta, n_B", CASES)
def test_penetration_and_normal_closed_form(R, p_B, delta, n_B) -> None:
    box = BoxContact("b", "ee", C, H, LinearSpring(1e4), R_WB=R, radius=RHO)
    p = C + R @ np.array(p_B)
    d, n = box.depth_and_normal(p)
    assert d == pytest.approx(delta, abs=1e-15)
    np.testing.assert_allclose(n, R @ np.array(n_B, dtype=float), atol=1e-13)
    # δ̇ = nᵀ ṗ; the closest point of the surface is p + (ρ − δ) n (outside: d = ρ − δ along n)
    v = np.array([0.01, -0.02, 0.03])
    assert box.penetration(p, v, 0.0)[1] == pytest.approx(float(R @ np.array(n_B, dtype=float) @ v), abs=1e-15)
    np.testing.assert_allclose(box.closest_point(p), p + (RHO - d) * n, atol=1e-13)


def test_point_contact_no_force_outside_and_sphere_reaches_past_edges() -> None:
    point = BoxContact("b", "ee", C, H, LinearSpring(1e4))
    sphere = BoxContact("b", "ee", C, H, LinearSpring(1e4), radius=RHO)
    corner_out = C + H + 0.001  # 1.73 mm from the corner
    assert not point.wrench(frame(corner_out), 0.0).any()
    f = sphere.wrench(frame(corner_out), 0.0)
    np.testing.assert_allclose(f[:3], 1e4 * (RHO - math.sqrt(3) * 0.001) * (-np.ones(3) / math.sqrt(3)), rtol=1e-12)
    assert not f[3:].any()
    assert not sphere.wrench(frame(C + H + 0.002), 0.0).any()  # 3.5 mm away


@pytest.mark.parametrize("law", [LinearSpring(2e4), KelvinVoigt(2e4, 40.0), HuntCrossley(3e5, 2.0, 1.5)],
                         ids=["spring", "kelvin-voigt", "hunt-crossley"])
@pytest.mark.parametrize("radius", [0.0, RHO])
def test_wrench_over_a_face_is_the_plane_contacts(law, radius) -> None:
    """Over the interior of the rotated box's +y face, BoxContact is PlaneContact for that
    face's plane moved ρ outwards, friction included."""
    fr = Coulomb(0.4, 0.01)
    box = BoxContact("b", "ee", C, H, law, R_WB=R_TILT, radius=radius, friction=fr)
    n = -R_TILT[:, 1]
    face_point = C + R_TILT @ np.array([0.0, H[1], 0.0])
    plane = PlaneContact("p", "ee", n, face_point - radius * n, law, friction=fr)
    rng = np.random.default_rng(3)
    for depth in (0.0005, 0.002, 0.004):  # δ into the face
        p = face_point + R_TILT @ np.array([rng.uniform(-0.1, 0.1), 0.0, rng.uniform(-0.02, 0.02)]) \
            + (depth - radius) * n
        v = rng.normal(size=3) * 0.01
        for t_s in (0.0, 1.0):
            np.testing.assert_allclose(box.wrench(frame(p, v), t_s), plane.wrench(frame(p, v), t_s), rtol=1e-12,
                                       atol=1e-12)
        lb = box.friction_linearisation(frame(p, v), 0.0)
        lp = plane.friction_linearisation(frame(p, v), 0.0)
        assert lb is not None and lp is not None
        np.testing.assert_allclose(lb.G, lp.G, atol=1e-9)
        np.testing.assert_allclose(lb.F, lp.F, atol=1e-12)


@pytest.mark.parametrize("p_B", [c[0] for c in CASES if c[1] > 0] + [(0.19, 0.05, 0.049)])
def test_spring_force_is_the_gradient_of_its_potential(p_B) -> None:
    """f = ∂U/∂p, U = ½ k δ², by central differences (a 1e-7 m step, away from the medial
    planes where ∂δ/∂p jumps)."""
    k = 3e4
    box = BoxContact("b", "ee", C, H, LinearSpring(k), R_WB=R_TILT, radius=RHO)
    p = C + R_TILT @ np.array(p_B)

    def U(x: np.ndarray) -> float:
        d = box.depth_and_normal(x)[0]
        return 0.5 * k * d * d if d > 0 else 0.0

    e, grad = 1e-7, np.zeros(3)
    for i in range(3):
        dp = np.zeros(3)
        dp[i] = e
        grad[i] = (U(p + dp) - U(p - dp)) / (2 * e)
    np.testing.assert_allclose(box.wrench(frame(p), 0.0)[:3], grad, rtol=1e-6, atol=1e-8)


def test_medial_plane_flips_the_face_and_keeps_the_depth() -> None:
    """Inside, across the medial plane of the +x/+z edge: δ continuous, n jumps (documented)."""
    box = BoxContact("b", "ee", np.zeros(3), H, LinearSpring(1e4))
    a, b = np.array([0.19, 0.0, 0.04 + 1e-9]), np.array([0.19, 0.0, 0.04 - 1e-9])  # 10 mm from both faces
    (da, na), (db, nb) = box.depth_and_normal(a), box.depth_and_normal(b)
    assert da == pytest.approx(db, abs=2e-9) and da == pytest.approx(0.01, abs=2e-9)
    np.testing.assert_array_equal(na, [0, 0, -1])
    np.testing.assert_array_equal(nb, [-1, 0, 0])


def test_bad_input_names_the_field() -> None:
    with pytest.raises(ConfigError, match=r"b\.half_extents: expected three positive"):
        BoxContact("b", "ee", C, (0.1, 0.0, 0.1), LinearSpring(1e4))
    with pytest.raises(ConfigError, match=r"b\.radius"):
        BoxContact("b", "ee", C, H, LinearSpring(1e4), radius=-1e-3)
    with pytest.raises(ConfigError, match=r"b\.law"):
        BoxContact("b", "ee", C, H, law=1e4)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"b\.R_WB"):
        BoxContact("b", "ee", C, H, LinearSpring(1e4), R_WB=np.diag([1.0, 1.0, -1.0]))


# -- the task file's box surface ---------------------------------------------------------------
def _task(**contact):
    from forcecontrol.task import TaskScenario

    return TaskScenario(contact={"offset_m": 0.01, **contact})


def test_a_task_box_has_its_face_where_the_plane_would_be() -> None:
    """contact.shape: box puts the block's +z face (z_B = −normal) ρ beyond the plane, so that
    over the face δ is the plane task's; its centre offset along the surface as given."""
    offset = (-0.03, 0.01, 0.0)
    box = _task(shape="box", box_half_extents_m=[0.04, 0.05, 0.03], box_center_offset_m=list(offset),
                tool_radius_m=RHO).build().plant.contacts[0]
    plane = _task().build().plant.contacts[0]
    assert isinstance(box, BoxContact) and isinstance(plane, PlaneContact)
    np.testing.assert_array_equal(box.R_WB, np.eye(3))
    np.testing.assert_allclose(box.center, plane.point + (RHO + 0.03) * plane.normal + np.array(offset), atol=1e-15)
    assert box.radius == RHO and box.law == plane.law
    for dp in ([0.0, 0.0, -0.012], [0.01, -0.02, -0.011], [0.0, 0.0, -0.009]):  # 2 and 1 mm in, 1 mm short
        p = plane.point + np.array(dp) + [0.0, 0.0, 0.01]
        assert box.penetration(p, np.zeros(3), 0.0)[0] == pytest.approx(plane.penetration(p, np.zeros(3), 0.0)[0],
                                                                         abs=1e-15)
    tilted = _task(shape="box", normal=[1.0, 0.0, 0.0]).build().plant.contacts[0]
    np.testing.assert_allclose(tilted.R_WB[:, 2], [-1.0, 0.0, 0.0], atol=1e-15)  # z_B = −n


def test_a_task_box_has_the_force_loop_of_its_face() -> None:
    box, plane = _task(shape="box").force_loop_model(), _task().force_loop_model()
    for w in (1.0, 30.0, 300.0):
        assert complex(box.open_loop(1j * w)) == pytest.approx(complex(plane.open_loop(1j * w)), rel=1e-12)


@pytest.mark.parametrize("field, value, message", [
    ("shape", "sphere", r"contact\.shape: expected 'plane' or 'box', got 'sphere'"),
    ("box_half_extents_m", [0.1, 0.0, 0.1], r"contact\.box_half_extents_m: expected three positive"),
    ("box_half_extents_m", [0.1, 0.1], r"contact\.box_half_extents_m"),
    ("box_center_offset_m", [0.0, 0.01, 0.02], r"contact\.box_center_offset_m: expected an offset along the surface"),
    ("tool_radius_m", -0.001, r"contact\.tool_radius_m"),
])
def test_a_task_box_refuses_bad_fields_naming_them(field, value, message) -> None:
    with pytest.raises(ConfigError, match=message):
        _task(**{"shape": "box", field: value})
