"""A box on MuJoCo (MujocoBox, MujocoPlant with a BoxContact) against the project's BoxContact.

Independent truth: the closed-form static equilibrium of a press (f_n = k δ, δ from
Pinocchio's pose through BoxContact's geometry, whose distances tests/environments/test_box.py
checks by hand); MuJoCo's inverse dynamics for the law at a face, an edge, a corner and inside;
the project's plant for a slide over an edge.
"""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from forcecontrol.environments import BoxContact, HuntCrossley, KelvinVoigt, LinearSpring  # noqa: E402
from forcecontrol.errors import ConfigError  # noqa: E402
from forcecontrol.robots.builtin import panda  # noqa: E402
from forcecontrol.sim import Plant  # noqa: E402
from forcecontrol.sim.mujoco_model import DEFAULT_TOOL_RADIUS, MujocoBox, MujocoModel  # noqa: E402
from forcecontrol.sim.mujoco_plant import MujocoPlant  # noqa: E402
from forcecontrol.spatial import log_so3, rot_z  # noqa: E402

TCP = "panda_hand_tcp"
RHO = DEFAULT_TOOL_RADIUS
H = np.array([0.05, 0.04, 0.03])  # the block's half extents [m]
DOWN = np.array([0.0, 0.0, -1.0])


@pytest.fixture(scope="module")
def robot():
    return panda()


def _tcp(robot, q=None):
    q = robot.q_home if q is None else q
    return robot.frame_state(q, np.zeros(robot.nq), TCP).p


def _block(robot, k, c=0.0, p_B=(0.0, 0.0, H[2] + RHO), R_WB=None, **kwargs) -> BoxContact:
    """A block placed so that the TCP at the home pose is at ``p_B`` [m] in the block's frame
    (default: over the top face's centre, the sphere touching it, δ = 0)."""
    R = np.eye(3) if R_WB is None else R_WB
    return BoxContact("block", TCP, _tcp(robot) - R @ np.array(p_B), H, KelvinVoigt(k, c), R_WB=R, radius=RHO,
                      **kwargs)


@pytest.mark.parametrize("law", [KelvinVoigt(1e4, 30.0), LinearSpring(1e4)], ids=["kelvin-voigt", "linear-spring"])
@pytest.mark.parametrize("p_B", [(0.01, 0.02, H[2] + RHO - 0.001), (H[0] + 0.0008, 0.01, H[2] + 0.0011)],
                         ids=["face", "edge"])
def test_coulomb_friction_in_its_band_is_the_projects_on_a_face_and_an_edge(robot, p_B, law):
    """A Coulomb μ = 0.3 (v_reg = 0.02 m/s) on the block, the tool sliding at 0.01 m/s in the
    tangent plane of its local normal (on the edge, tilted), MuJoCo's inverse dynamics at
    q̈ = 0 with the stick slope c_t = μ f_n/v_reg that MujocoPlant sets: the contact force is
    BoxContact's, friction included (μ f_n v_t/v_reg inside the band), to 1e-9 relative
    (measured 6e-14 and 2e-13: inside the elliptic cone the rows are exact). A law without
    damping (LinearSpring) is accepted as a plane's is: with v_reg the stick slope comes from
    f_n, not from the law's damping."""
    from forcecontrol.environments import Coulomb

    q = robot.q_home
    R = rot_z(-0.5)
    p = _tcp(robot, q)
    contact = BoxContact("block", TCP, p - R @ np.array(p_B), H, law, R_WB=R, radius=RHO,
                         friction=Coulomb(0.3, 0.02))
    assert MujocoPlant(Plant(robot, [contact]))._friction  # the plant sets its stick slope each step
    delta, n = contact.depth_and_normal(p)
    t = np.cross(n, [0.0, 1.0, 0.0])
    v = 0.01 * t / np.linalg.norm(t)  # tangential: δ̇ = 0
    mm = MujocoModel(robot, TCP, [], boxes=[MujocoBox.from_contact(contact)])
    mm.set_stick_damping("block", 0.3 * 1e4 * delta / 0.02)
    J = robot.frame_state(q, np.zeros(robot.nq), TCP).J
    qd = np.linalg.pinv(J) @ np.r_[v, np.zeros(3)]
    fs = robot.frame_state(q, qd, TCP)
    mm.set_state(q, qd)
    mm.data.qacc[:] = 0.0
    mujoco.mj_inverse(mm.model, mm.data)
    expected = contact.wrench(fs, 0.0)[:3]
    assert np.linalg.norm(expected - (expected @ n) * n) > 0.5  # friction acts
    np.testing.assert_allclose(mm.contact_wrench("block")[:3], expected, rtol=0, atol=1e-9 * np.linalg.norm(expected))


def _pulled(plant, robot, target, steps, *, K, D, dt=1e-3):
    """The TCP pulled by a Cartesian spring (K [N/m], D [N s/m], (3, 3) in W; its orientation
    held by 30 N m/rad, 3 N m s/rad; joint damping 2 N m s/rad) toward ``target(t)`` [m, W]
    for ``steps`` steps of ``plant``; (the contact force [N, W] and the TCP [m] along the run,
    the last Terms)."""
    plant.set_step(dt, "semi-implicit-euler")
    plant.reset()
    R0 = robot.frame_state(robot.q_home, np.zeros(robot.nq), TCP).R
    q, qd = robot.q_home.copy(), np.zeros(robot.nq)
    out = np.empty((steps, 6))
    for i in range(steps):
        t = i * dt
        terms = plant.terms(q, qd, t)
        fs = terms.state.frames[TCP]
        f = K @ (target(t) - fs.p) - D @ fs.v[:3]
        m = 30.0 * log_so3(R0 @ fs.R.T) - 3.0 * fs.v[3:]
        tau = terms.state.g + fs.J.T @ np.r_[f, m] - 2.0 * qd
        out[i] = np.r_[terms.wrenches[0][:3], fs.p]
        q, qd = plant.step("semi-implicit-euler", q, qd, t, dt, tau)
    return out, plant.terms(q, qd, steps * dt)


@pytest.mark.parametrize("where, p_B, into_B", [
    # over the top face's interior, pulled 3 mm down into it
    ("face", (-0.02, 0.01, H[2] + RHO), (0.0, 0.0, -1.0)),
    # the sphere's centre 1.2 mm past the +x edge and 1.2 mm above the top face, pulled 3 mm
    # along the edge's diagonal (−1, 0, −1)/√2 (the spring and the contact force along it);
    # a stiff spring across it keeps the tool from rolling off the edge onto a face
    ("edge", (H[0] + 0.0012, 0.0, H[2] + 0.0012), (-1.0, 0.0, -1.0)),
])
def test_a_static_press_gives_the_boxs_stiffness_and_law(robot, where, p_B, into_B):
    """The Panda pulled for 1.5 s into the block (1e4 N/m, 30 N s/m; turned 0.3 rad about z) on
    MujocoPlant: f_n/δ = k to 1e-6 (the planes' tolerance) with δ the sphere's BoxContact
    penetration at MuJoCo's state, and MuJoCo's force is BoxContact's (k δ + c δ̇) n there,
    direction included, to 1e-6 of f_n. Over the edge the normal is tilted 45° from both
    faces' (the sphere on the edge, eq. 1 of BoxContact)."""
    R = rot_z(0.3)
    contact = _block(robot, 1e4, 30.0, p_B, R_WB=R)
    mp = MujocoPlant(Plant(robot, [contact]))
    assert mp.model.tool_radius == RHO and mp.model.plane_law("block") == pytest.approx((1e4, 30.0), rel=1e-12)
    u = R @ np.array(into_B) / np.linalg.norm(into_B)
    target = _tcp(robot) + 0.003 * u
    P = np.outer(u, u)
    _, terms = _pulled(mp, robot, lambda t: target, 1500, K=3000.0 * P + 3e4 * (np.eye(3) - P),
                       D=150.0 * P + 500.0 * (np.eye(3) - P))
    fs = terms.state.frames[TCP]
    delta, n = contact.depth_and_normal(fs.p)
    f = terms.wrenches[0][:3]
    f_n = float(f @ n)
    assert 2e-4 < delta < 2e-3
    assert f_n / delta == pytest.approx(1e4, rel=1e-6)
    np.testing.assert_allclose(f, contact.wrench(fs, 2.0)[:3], rtol=0, atol=1e-6 * f_n)
    # on the face its normal; on the edge the diagonal, both faces 45° away (measured 2.2e-7 off it)
    np.testing.assert_allclose(n, u, atol=1e-5)


@pytest.mark.parametrize("p_B", [
    (0.01, 0.02, H[2] + RHO - 0.001),                      # over the top face
    (H[0] + 0.0008, 0.01, H[2] + 0.0011),                   # over an edge
    (-H[0] - 0.0006, H[1] + 0.0009, H[2] + 0.0007),         # over a corner
    (H[0] - 0.004, 0.0, H[2] - 0.002),                      # centre inside, nearer the top face
], ids=["face", "edge", "corner", "inside"])
def test_inverse_dynamics_gives_the_law_at_faces_edges_and_corners(robot, p_B):
    """The block placed so that the TCP is at ``p_B`` in its frame, the tool translating at
    0.01 m/s, MuJoCo's inverse dynamics at q̈ = 0 (no m_R δ̈): the contact force is BoxContact's
    (k δ + c δ̇) n with ρ = the tool sphere's radius, to 1e-9 relative; so is the sphere's δ."""
    q = robot.q_home
    R = rot_z(-0.5)
    p = _tcp(robot, q)
    contact = BoxContact("block", TCP, p - R @ np.array(p_B), H, KelvinVoigt(1e4, 30.0), R_WB=R, radius=RHO)
    mm = MujocoModel(robot, TCP, [], boxes=[MujocoBox.from_contact(contact)])
    J = robot.frame_state(q, np.zeros(robot.nq), TCP).J
    v = np.array([0.004, -0.006, -0.0075])
    qd = np.linalg.pinv(J) @ np.r_[v, np.zeros(3)]
    fs = robot.frame_state(q, qd, TCP)
    mm.set_state(q, qd)
    mm.data.qacc[:] = 0.0
    mujoco.mj_inverse(mm.model, mm.data)
    expected = contact.wrench(fs, 0.0)[:3]
    assert np.linalg.norm(expected) > 1.0
    np.testing.assert_allclose(mm.contact_wrench("block")[:3], expected, rtol=0, atol=1e-9 * np.linalg.norm(expected))
    # MuJoCo's own sphere–box collision: its contact distance (between the sphere's surface and
    # the box, margin 0) is −δ, its normal (sphere → box) is n, BoxContact's with the same ρ
    delta, n = contact.depth_and_normal(fs.p)
    delta_mj, n_mj = _mujoco_depth_and_normal(mm, "block")
    assert delta_mj == pytest.approx(delta, rel=0, abs=1e-12)
    np.testing.assert_allclose(n_mj, n, rtol=0, atol=1e-12)


def _mujoco_depth_and_normal(mm: MujocoModel, box: str) -> tuple[float, np.ndarray]:
    """(δ [m], n (3,) in W) of the one contact MuJoCo's collision found between the tool
    sphere and the box geom ``box`` at its last forward pass: δ = margin − dist (the
    contact's distance between the surfaces, the sphere's radius inside it) and n the
    contact frame's first row (from geom1, the sphere, to geom2, the box)."""
    found = [mm.data.contact[i] for i in range(mm.data.ncon) if mm.data.contact[i].geom2 == mm.plane_geom_ids[box]]
    assert len(found) == 1 and found[0].geom1 == mm.geom_id
    con = found[0]
    return float(con.includemargin - con.dist), np.array(con.frame[:3])


def _slide_over_the_edge(robot, on_mujoco: bool, steps=900):
    """The TCP pulled (:func:`_pulled`, 1e4 N/m, 200 N s/m) toward a target that runs, in
    0.6 s (a cubic blend of its arc length), 1 mm inside the surface the sphere's centre
    touches: 8 mm along the top face to the +x edge, a quarter circle of 1 mm radius about
    the edge, 8 mm down the +x side face. The tool slides over the top face, rolls over the
    edge and ends on the side, pressing with about 5 N. (The contact force [N, W] and the TCP
    [m] along the run.)"""
    contact = _block(robot, 1e4, 30.0, (H[0] - 0.008, 0.0, H[2] + RHO))
    plant = Plant(robot, [contact])
    edge = contact.center + np.array([H[0], 0.0, H[2]])
    r, a, L = 0.001, 0.008, 0.016 + 0.0005 * np.pi  # the target's distance from the edge, the straight runs, the length

    def target(t: float) -> np.ndarray:
        u = min(t / 0.6, 1.0)
        s = (3 * u**2 - 2 * u**3) * L
        if s < a:  # along the top
            return edge + np.array([s - a, 0.0, r])
        if s < L - a:  # about the edge
            phi = (s - a) / r
            return edge + r * np.array([np.sin(phi), 0.0, np.cos(phi)])
        return edge + np.array([r, 0.0, -(s - (L - a))])  # down the side

    out, _ = _pulled(MujocoPlant(plant) if on_mujoco else plant, robot, target, steps, K=1e4 * np.eye(3),
                     D=200.0 * np.eye(3))
    return out


def test_a_slide_over_an_edge_onto_the_side_is_the_projects_on_mujoco(robot):
    """The slide of :func:`_slide_over_the_edge` (0.9 s) on both plants: on the top face first
    (n = −z), over the edge (some 40 ms with n between the faces'), on the side at the end
    (n = −x). MuJoCo's contact force is the project plant's to 5e-3 N all along (the force is
    3.5 to 8 N; measured 1.1e-3 N, at the first touch, and 3.8e-4 N over the edge), the TCP to
    1e-6 m (measured 2.6e-8 m)."""
    ours, theirs = _slide_over_the_edge(robot, False), _slide_over_the_edge(robot, True)
    f = np.linalg.norm(ours[:, :3], axis=1)
    assert f[50:].min() > 3.0  # in contact all along after the first instants
    n = ours[50:, :3] / f[50:, None]
    np.testing.assert_allclose(n[50], DOWN, atol=1e-9)             # on the top face
    np.testing.assert_allclose(n[-1], [-1.0, 0.0, 0.0], atol=1e-9)  # on the +x side face
    tilt = np.degrees(np.arccos(-n[:, 2]))
    assert np.count_nonzero((tilt > 10.0) & (tilt < 80.0)) > 20  # rolling over the edge
    np.testing.assert_allclose(n[:, 1], 0.0, atol=1e-9)  # in the plane of the slide
    assert np.abs(theirs[:, :3] - ours[:, :3]).max() < 5e-3
    assert np.abs(theirs[:, 3:] - ours[:, 3:]).max() < 1e-6


def test_what_mujoco_cannot_express_of_a_box_is_refused(robot):
    point = BoxContact("block", TCP, _tcp(robot) - [0, 0, 0.1], H, LinearSpring(1e4))  # ρ = 0: a point
    with pytest.raises(ConfigError, match=r"sim\.plant: .*block\.radius: MuJoCo's tool is a sphere"):
        MujocoPlant(Plant(robot, [point]))
    hc = BoxContact("block", TCP, _tcp(robot) - [0, 0, 0.1], H, HuntCrossley(1e5), radius=RHO)
    with pytest.raises(ConfigError, match=r"sim\.plant: .*block\.law: MuJoCo expresses LinearSpring or KelvinVoigt"):
        MujocoPlant(Plant(robot, [hc]))
    two = [BoxContact(f"b{i}", TCP, _tcp(robot) - [0.2 * i, 0, 0.1], H, LinearSpring(1e4), radius=r)
           for i, r in enumerate((RHO, 2 * RHO))]
    with pytest.raises(ConfigError, match=r"sim\.plant: .*different radii"):
        MujocoPlant(Plant(robot, two))
    with pytest.raises(ConfigError, match=r"block\.radius: expected the tool sphere's radius"):
        MujocoModel(robot, TCP, [], boxes=[MujocoBox("block", [0, 0, 0], H, 1e4, radius=2 * RHO)])
    with pytest.raises(ConfigError, match=r"block\.half_extents"):
        MujocoBox("block", [0, 0, 0], [0.1, -0.1, 0.1], 1e4)


def test_the_press_box_example_holds_its_spec_on_both_plants():
    """examples/press_box.yaml (a guarded press of 10 N on the block's top face 6 mm from its
    edge, then a 4 mm slide toward it) in full on each plant: every spec claim holds on both,
    the contact force on MuJoCo is ours to 5e-3 N (measured 9.1e-4 N, at the first touch;
    3.9e-5 N after 0.6 s), and the tool ends over the face, its sphere 2 mm short of the edge."""
    from pathlib import Path

    from forcecontrol.task import load_task

    path = Path(__file__).resolve().parents[2] / "examples" / "press_box.yaml"
    runs = {plant: load_task(path, {"sim.plant": plant}).run() for plant in ("forcecontrol", "mujoco")}
    for run in runs.values():
        assert run.claims and all(c.status == "reproduced" for c in run.claims)
    ours, theirs = (runs[p].result for p in ("forcecontrol", "mujoco"))
    assert theirs.metadata["plant"]["name"] == "mujoco"
    assert np.abs(theirs["h_true_surface"] - ours["h_true_surface"]).max() < 5e-3
    box = load_task(path).build().plant.contacts[0]
    p_B = box.R_WB.T @ (theirs["p_panda_hand_tcp"][-1] - box.center)
    assert p_B[0] == pytest.approx(box.half_extents[0] - 0.002, abs=1e-4)


def test_a_task_box_without_a_tool_radius_is_refused_on_mujoco_naming_the_task_field():
    """A task's box touched by a bare point (``contact.tool_radius_m: 0``) runs on the project's
    plant; on MuJoCo, whose tool is a sphere, the refusal names the task's field, not the
    BoxContact's radius the task builds from it."""
    from pathlib import Path

    from forcecontrol.task import load_task

    path = Path(__file__).resolve().parents[2] / "examples" / "press_box.yaml"
    assert load_task(path, {"contact.tool_radius_m": 0.0}).contact.tool_radius_m == 0.0
    # (an override's error is prefixed with its path: "sim.plant: contact.tool_radius_m: ...")
    with pytest.raises(ConfigError, match=r"^(sim\.plant: )?contact\.tool_radius_m: expected a radius > 0 \[m\] with "
                                          r"sim\.plant=mujoco \(MuJoCo touches a box with the tool's sphere\), got 0\.0$"):
        load_task(path, {"contact.tool_radius_m": 0.0, "sim.plant": "mujoco"})
