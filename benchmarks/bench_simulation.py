"""The physics step and whole simulations.

1. One plant step of the Panda pressing on a plane (Kelvin–Voigt, semi-implicit Euler),
   against its floor measured in the same run, interleaved (``_interleave.py``): forward
   kinematics, the tool frame's Jacobian, the contact force in plain floats and
   Pinocchio's ABA, then the Euler update. The ratio is the figure to read; then the step's
   parts, each timed alone against the same floor (:func:`_plant_step_parts`). Where MuJoCo is
   installed, also against its peer, interleaved: MuJoCo's ``mj_step`` of the same robot
   pressing the same plane (the exact solref mapping, Euler, the same dt) from the same state.
2. The closed-form planar arm's state (2 links, the tip frame): the compiled kernel
   (numba, ``forcecontrol[fast]``) against the Python floats, interleaved, when numba is
   installed.
3. Real-time factors (simulated seconds per wall-clock second) of the demo scenarios, by the
   reference loop ``simulate(setup)`` and by ``Scenario.simulate()`` (what ``forcecontrol
   run`` does, the set-up's build included: the compiled closed loop of ``sim.batched``
   where the structure is carried); each run once to warm up, then ``--repeat`` times, the
   best run reported. demo-impedance-panda also against its lean peer in the same run
   (:func:`lean_panda_peer`: the floor of the plant step and the lean law, the same steps,
   checked on its mean contact force), the ratio of the wall times printed with each run.

Run: ``python benchmarks/bench_simulation.py`` (single-threaded BLAS).
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import re  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
from scipy.linalg import lapack  # noqa: E402

from _interleave import interleaved_medians  # noqa: E402
from forcecontrol.environments import KelvinVoigt, PlaneContact  # noqa: E402
from forcecontrol.robots import PlanarArm, chiaverini_2link, compiled, panda  # noqa: E402
from forcecontrol.scenarios import apply_overrides  # noqa: E402
from forcecontrol.scenarios.base import get_scenario  # noqa: E402
from forcecontrol.sim import Plant, simulate  # noqa: E402

TARGETS = {"demo-impedance-panda": 20.0, "demo-impedance-planar": 200.0}  # issue 16
LEAN_PEERS = {"demo-impedance-panda": lambda name: lean_panda_peer(name)}
FRAME = "panda_hand_tcp"
DT = 1e-4  # [s]
K, D = 1e4, 50.0  # [N/m], [N s/m]


def plant_step_rows(rounds: int, batch: int) -> list[dict]:
    robot = panda()
    rng = np.random.default_rng(0)
    q = robot.q_home + rng.normal(0, 0.05, robot.nq)
    qd = rng.normal(0, 0.1, robot.nq)
    tau = rng.normal(0, 2.0, robot.nq)
    n = np.array([0.0, 0.0, -1.0])  # into the table
    point = robot.frame_state(q, qd, FRAME).p - 2e-3 * n  # 2 mm in
    plant = Plant(robot, [PlaneContact("table", FRAME, normal=n, point=point, law=KelvinVoigt(K, D))])
    plant.set_step(DT)
    model, data = robot.model, robot.data
    fid, lwa = robot.frame_id(FRAME), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    px, py, pz = point.tolist()

    def floor(q: np.ndarray, qd: np.ndarray, tau: np.ndarray):
        pin.forwardKinematics(model, data, q, qd)
        pin.computeJointJacobians(model, data)
        p = pin.updateFramePlacement(model, data, fid).translation
        J = pin.getFrameJacobian(model, data, fid, lwa)
        vz = float(J[2] @ qd)
        delta, delta_dot = pz - float(p[2]), -vz  # n = −z
        f = max(0.0, K * delta + D * delta_dot)
        qdd = pin.aba(model, data, q, qd, tau + f * J[2])  # τ − Jᵀ h with h = f n = −f z
        qd_new = qd + DT * qdd
        return q + DT * qd_new, qd_new

    ours = plant.step("semi-implicit-euler", q, qd, 0.0, DT, tau)
    lean = floor(q, qd, tau)
    gap = max(float(np.max(np.abs(a - b))) for a, b in zip(ours, lean))
    if not gap <= 1e-12:
        raise SystemExit(f"the floor is not the same step: max |x - x_floor| = {gap:g}")
    res = interleaved_medians({
        "plant step": lambda: plant.step("semi-implicit-euler", q, qd, 0.0, DT, tau),
        "floor": lambda: floor(q, qd, tau),
    }, rounds=rounds, batch=batch)
    rows = [
        {"what": "Panda plant step in contact", "median_us": round(res["plant step"]["median_us"], 2),
         "floor_us": round(res["floor"]["median_us"], 2),
         "ratio": round(res["plant step"]["median_us"] / res["floor"]["median_us"], 2),
         "floor": "FK + frame Jacobian + contact force + ABA + Euler update"},
    ]
    rows.append(_plant_step_parts(plant, q, qd, tau, floor, rounds, batch))
    peer = _mujoco_step(robot, n, point, q, qd, tau)
    if peer is not None:
        res = interleaved_medians({
            "plant step": lambda: plant.step("semi-implicit-euler", q, qd, 0.0, DT, tau),
            "mj_step": peer,
        }, rounds=rounds, batch=batch)
        rows.append({"what": "Panda plant step in contact, against MuJoCo",
                     "median_us": round(res["plant step"]["median_us"], 2),
                     "floor_us": round(res["mj_step"]["median_us"], 2),
                     "ratio": round(res["plant step"]["median_us"] / res["mj_step"]["median_us"], 2),
                     "floor": "MuJoCo's mj_step of the same robot pressing the same plane (Euler, the same dt)"})
    return rows


def _plant_step_parts(plant, q, qd, tau, floor, rounds: int, batch: int) -> dict:
    """Where the plant step's time goes, each part timed alone, interleaved with the floor.
    On the compiled step (numba installed, ``Plant.plane_step``): the contact frame's origin
    and Jacobian (``CompiledPlaneStep.frames``), the compiled contact force and net torque
    (``_plane_kernel.step_torque``), Pinocchio's ABA and the compiled Euler update; on the
    Python step: the frame's origin, Jacobian and twist (``step_origins``), the contact's
    evaluation (``Contact.evaluate``), the reaction torque τ − Jᵀh and the articulated-body
    algorithm (``forward_dynamics_at``). The rest of the step is the plant's dispatch (and
    on the Python step the Euler update) and the hard-stop test."""
    robot, (contact,) = plant.robot, plant.contacts
    fast = plant.plane_step() if plant.compiled_step else None
    if fast is not None:
        from forcecontrol.sim import _plane_kernel as kern

        model, data = robot.model, robot.data
        q_new, qd_new, qdd = q.copy(), qd.copy(), np.zeros(robot.nq)
        lo, hi = plant._q_lo, plant._q_hi
        parts = {
            "frames": lambda: fast.frames(model, data, q),
            "contact and net torque (compiled)": lambda: kern.step_torque(fast.P, fast.JS, qd, fast.planes, fast.S,
                                                                          fast.W, fast.R, tau, robot._damping,
                                                                          fast.tau_net),
            "ABA": lambda: pin.aba(model, data, q, qd, tau),
            "Euler update (compiled)": lambda: kern.euler_update(q_new, qd_new, qdd, DT, lo, hi, True, math.inf),
        }
        rest_is = "dispatch, the contacts' check, copies, hard stops"
    else:
        frames = plant.frames
        p, J, v = robot.step_origins(q, qd, frames)[contact.frame]
        h, _ = contact.evaluate(p, v[:3], 0.0)

        def reaction():
            external = np.zeros(robot.nq)
            external += J.T.dot(h)  # as the plant adds it
            return tau - external

        parts = {
            "step_origins": lambda: robot.step_origins(q, qd, frames),
            "evaluate": lambda: contact.evaluate(p, v[:3], 0.0, True),
            "reaction": reaction,
            "ABA": lambda: robot.forward_dynamics_at(q, qd, tau),
        }
        rest_is = "dispatch, Euler, hard stops"
    res = interleaved_medians({"plant step": lambda: plant.step("semi-implicit-euler", q, qd, 0.0, DT, tau),
                               **parts, "floor": lambda: floor(q, qd, tau)}, rounds=rounds, batch=batch)
    floor_us = res["floor"]["median_us"]
    shares = {name: round(res[name]["median_us"] / floor_us, 2) for name in parts}
    rest = res["plant step"]["median_us"] / floor_us - sum(res[name]["median_us"] for name in parts) / floor_us
    return {"what": "Panda plant step in contact, its parts", "median_us": round(res["plant step"]["median_us"], 2),
            "floor_us": round(floor_us, 2), "ratio": round(res["plant step"]["median_us"] / floor_us, 2),
            "floor": "the floor; parts in floors: " + ", ".join(f"{k} {x:.2f}" for k, x in shares.items())
                     + f", the rest ({rest_is}) {rest:.2f}"}


def _mujoco_step(robot, n, point, q, qd, tau):
    """One MuJoCo step of the Panda on the same Kelvin–Voigt plane from the same state (the
    state and torque set before each step), or None without MuJoCo."""
    try:
        from forcecontrol.sim.mujoco_model import MujocoModel, MujocoPlane
    except ImportError:  # pragma: no cover - MuJoCo is optional
        return None
    try:
        mm = MujocoModel(robot, FRAME, [MujocoPlane("table", n, point, K, D)], timestep=DT)
    except Exception as exc:  # noqa: BLE001 - MuJoCo not installed or too old: no peer
        print(f"(no MuJoCo peer: {exc})")
        return None
    mj, m, d = mm._mj, mm.model, mm.data

    def step():
        d.qpos[:] = q
        d.qvel[:] = qd
        d.qfrc_applied[:] = tau
        mj.mj_step(m, d)

    return step


def planar_state_rows(rounds: int, batch: int) -> list[dict]:
    if not compiled.AVAILABLE:
        return []
    spec = dict(chiaverini_2link()._init_args)
    fast, plain = PlanarArm(**{**spec, "compiled": True}), PlanarArm(**{**spec, "compiled": False})
    q, qd, frames = np.array([-0.6, 1.6]), np.array([0.3, -0.2]), ("tip",)
    res = interleaved_medians({"compiled": lambda: fast.state(q, qd, frames),
                               "python": lambda: plain.state(q, qd, frames)}, rounds=rounds, batch=batch)
    return [{"what": "planar arm state (2 links, tip), compiled", "median_us": round(res["compiled"]["median_us"], 2),
             "floor_us": round(res["python"]["median_us"], 2),
             "ratio": round(res["compiled"]["median_us"] / res["python"]["median_us"], 2),
             "floor": "the same closed forms in Python floats"}]


def lean_panda_peer(name: str):
    """The lean peer of a Panda impedance demo: the same control steps, physics steps per
    control step, contact and law, written as the floor of the plant step (forward
    kinematics, the frame Jacobian, the contact force in plain floats, ABA, Euler) and the
    lean law of ``bench_control_step.py`` (quaternion error, pseudo-inverse with the null-space
    posture term) on the set-up's reference, the true contact wrench as the measurement: no
    sensor model (noise), no actuator model (the effort clip), no safety layer, no log.
    Returns ``run() -> (wall [s], mean normal force over the last half [N])``."""
    setup = get_scenario(name).build()
    robot, ctrl = setup.plant.robot, setup.controller
    (contact,) = setup.plant.contacts
    law = contact.law
    if not (isinstance(contact, PlaneContact) and isinstance(law, KelvinVoigt) and contact.friction is None
            and contact.motion(0.0) == (0.0, 0.0, 0.0) and ctrl.orientation == "quaternion" and ctrl.rows == tuple(range(6))
            and not robot._damped and not ctrl.model._damped and ctrl.damping == 0.0):
        raise SystemExit(f"{name}: the lean peer covers a fixed frictionless Kelvin-Voigt plane and the full quaternion law")
    k_c, d_c = law.k, law.d
    nx, ny, nz = contact.normal.tolist()
    cx, cy, cz = contact.point.tolist()
    model, data, fid = robot.model, robot.data, robot.frame_id(contact.frame)
    cmodel, cdata, cfid = ctrl.model.model, ctrl.model.data, ctrl.model.frame_id(ctrl.frame)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    K_M_inv, K_D, K_P = ctrl.K_M_inv, ctrl.K_D, ctrl.K_P
    K_n, D_n, q_null = ctrl.null_stiffness, ctrl.null_damping, np.asarray(ctrl.q_null, dtype=float)
    nvec = contact.normal
    dt = 1.0 / setup.control_rate_hz
    steps = int(round(setup.duration * setup.control_rate_hz))
    sub = simulate(get_scenario(name).build()).metadata["substeps"]
    h_phys = dt / sub

    def contact_force(q, qd):
        """(f_n [N], J (6, n)) at (q, q̇): the frame's kinematics and the normal law."""
        pin.forwardKinematics(model, data, q, qd)
        pin.computeJointJacobians(model, data)
        px, py, pz = pin.updateFramePlacement(model, data, fid).translation.tolist()
        J = pin.getFrameJacobian(model, data, fid, lwa)
        vx, vy, vz = (J[:3] @ qd).tolist()
        delta = nx * (px - cx) + ny * (py - cy) + nz * (pz - cz)
        f = k_c * delta + d_c * (nx * vx + ny * vy + nz * vz) if delta > 0.0 else 0.0
        return (f if f > 0.0 else 0.0), J

    def euler(q, qd, tau, f, J):
        qdd = pin.aba(model, data, q, qd, tau - f * (J[:3].T @ nvec))
        qd = qd + h_phys * qdd
        return q + h_phys * qd, qd

    def law_torque(q, qd, h, ref):
        pin.computeAllTerms(cmodel, cdata, q, qd)
        oMf = pin.updateFramePlacement(cmodel, cdata, cfid)
        J = pin.getFrameJacobian(cmodel, cdata, cfid, lwa)
        Jdqd = pin.getFrameClassicalAcceleration(cmodel, cdata, cfid, lwa).vector
        E = ref.R_d @ oMf.rotation.T
        w4 = 2.0 * math.sqrt(1.0 + E[0, 0] + E[1, 1] + E[2, 2])
        e = np.empty(6)
        e[:3] = ref.p_d - oMf.translation
        e[3], e[4], e[5] = (E[2, 1] - E[1, 2]) / w4, (E[0, 2] - E[2, 0]) / w4, (E[1, 0] - E[0, 1]) / w4
        a = np.concatenate((ref.a_d, ref.wd_d)) + K_M_inv @ (K_D @ (np.concatenate((ref.v_d, ref.w_d)) - J @ qd)
                                                            + K_P @ e - h)
        q0dd = K_n * (q_null - q) - D_n * qd
        _, y, _ = lapack.dposv(J @ J.T, np.column_stack((a - Jdqd, J @ q0dd)))
        return cdata.M @ (J.T @ (y[:, 0] - y[:, 1]) + q0dd) + cdata.nle + J.T @ h

    def run():
        q, qd = np.array(setup.q0, dtype=float), np.zeros(robot.nq)
        h = np.zeros(6)
        forces = np.empty(steps)
        t0 = time.perf_counter()
        for k in range(steps):
            f, J = contact_force(q, qd)
            forces[k] = f
            h[:3] = f * nvec
            tau = law_torque(q, qd, h, setup.reference(k * dt))
            q, qd = euler(q, qd, tau, f, J)
            for _ in range(sub - 1):
                q, qd = euler(q, qd, tau, *contact_force(q, qd))
        return time.perf_counter() - t0, float(np.mean(forces[steps // 2:]))

    return run


def real_time_rows(repeat: int) -> list[dict]:
    """Each demo two ways: ``simulate(setup)``, the reference loop (the set-up built outside
    the timing), and ``Scenario.simulate()``, what ``forcecontrol run`` does (build included;
    the compiled closed loop where the scenario's structure is carried)."""
    rows = []
    for name, target in TARGETS.items():
        sc = get_scenario(name)
        hows = ["simulate(setup)", "Scenario.simulate()"]
        if name == "demo-impedance-panda" and _has_mujoco():
            hows.append("sim.plant=mujoco")
        for how in hows:
            def once():
                if how == "sim.plant=mujoco":
                    on_mujoco = apply_overrides(sc, {"sim.plant": "mujoco"})
                    t0 = time.perf_counter()
                    return on_mujoco.simulate(), time.perf_counter() - t0
                if how == "Scenario.simulate()":
                    t0 = time.perf_counter()
                    return sc.simulate(), time.perf_counter() - t0
                setup = sc.build()
                t0 = time.perf_counter()
                return simulate(setup), time.perf_counter() - t0
            once()
            best = float("inf")
            for _ in range(repeat):
                result, wall = once()
                best = min(best, wall)
            factor = sc.sim.duration / best
            rows.append({"scenario": name, "how": how, "loop": result.metadata.get("simulator", "reference"),
                         "simulated_s": sc.sim.duration, "wall_s": round(best, 4),
                         "real_time_factor": round(factor, 1), "target": target, "met": factor >= target,
                         "substeps": result.metadata["substeps"]})
            if how == "simulate(setup)":
                ours_force = float(np.mean(np.linalg.norm(result[f"h_true_{result.metadata['contacts'][0]}"][:, :3],
                                                          axis=1)[len(result.t) // 2:]))
        if name in LEAN_PEERS:
            peer = LEAN_PEERS[name](name)
            peer()
            wall, force = min(peer() for _ in range(repeat))
            if not abs(force - ours_force) <= 0.02 * abs(ours_force):
                raise SystemExit(f"{name}: the lean peer's mean contact force {force:.4g} N is not the run's "
                                 f"{ours_force:.4g} N (within 2 %): it is not the same run")
            peer_factor = sc.sim.duration / wall
            rows.append({"scenario": name, "how": "lean peer", "loop": "lean", "simulated_s": sc.sim.duration,
                         "wall_s": round(wall, 4), "real_time_factor": round(peer_factor, 1), "target": target,
                         "met": peer_factor >= target, "substeps": rows[-2]["substeps"]})
            for r in rows[-3:-1]:
                r["ratio_to_lean_peer"] = round(peer_factor / r["real_time_factor"], 2)
    return rows


def _has_mujoco() -> bool:
    import importlib.util

    return importlib.util.find_spec("mujoco") is not None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=40)
    ap.add_argument("--batch", type=int, default=250)
    ap.add_argument("--skip-scenarios", action="store_true", help="only the plant step")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    steps = plant_step_rows(args.rounds, args.batch) + planar_state_rows(args.rounds, args.batch)
    rows = [] if args.skip_scenarios else real_time_rows(args.repeat)
    if args.json:
        print(json.dumps({"plant_step": steps, "scenarios": rows}))
        return
    for s in steps:
        print(f"{s['what']}: {s['median_us']} us = {s['ratio']:.2f} x ({s['floor_us']} us: {s['floor']})")
    for r in rows:
        module = re.search(r"forcecontrol\.sim\.\w+", r["loop"])
        loop = {"reference": "", "lean": ", lean plant + lean law"}.get(
            r["loop"], f", the loop of {module.group(0) if module else r['loop']}")
        peer = (f"; {r['ratio_to_lean_peer']:.2f} x the lean peer's wall time" if "ratio_to_lean_peer" in r else "")
        print(
            f"{r['scenario']} by {r['how']}: {r['real_time_factor']}x real time (target {r['target']}x, "
            f"{'met' if r['met'] else 'not met'}; {r['simulated_s']} s simulated in {r['wall_s']} s, "
            f"{r['substeps']} physics steps per control step{loop}{peer})"
        )


if __name__ == "__main__":
    main()
