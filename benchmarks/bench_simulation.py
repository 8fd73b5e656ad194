"""The physics step and whole simulations.

1. One plant step of the Panda pressing on a plane (Kelvin–Voigt, semi-implicit Euler),
   against its floor measured in the same run, interleaved (``_interleave.py``): forward
   kinematics, the tool frame's Jacobian, the contact force in plain floats and
   Pinocchio's ABA, then the Euler update. The ratio is the figure to read.
2. The closed-form planar arm's state (2 links, the tip frame): the compiled kernel
   (numba, ``forcecontrol[fast]``) against the Python floats, interleaved, when numba is
   installed.
3. Real-time factors (simulated seconds per wall-clock second) of the demo scenarios, by the
   reference loop ``simulate(setup)`` and by ``Scenario.simulate()`` (what ``forcecontrol
   run`` does, the set-up's build included: the compiled closed loop of ``sim.batched``
   where the structure is carried); each run once to warm up, then ``--repeat`` times, the
   best run reported.

Run: ``python benchmarks/bench_simulation.py`` (single-threaded BLAS).
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from _interleave import interleaved_medians  # noqa: E402
from forcecontrol.environments import KelvinVoigt, PlaneContact  # noqa: E402
from forcecontrol.robots import PlanarArm, chiaverini_2link, compiled, panda  # noqa: E402
from forcecontrol.scenarios.base import get_scenario  # noqa: E402
from forcecontrol.sim import Plant, simulate  # noqa: E402

TARGETS = {"demo-impedance-panda": 20.0, "demo-impedance-planar": 200.0}  # issue 16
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
    return [
        {"what": "Panda plant step in contact", "median_us": round(res["plant step"]["median_us"], 2),
         "floor_us": round(res["floor"]["median_us"], 2),
         "ratio": round(res["plant step"]["median_us"] / res["floor"]["median_us"], 2),
         "floor": "FK + frame Jacobian + contact force + ABA + Euler update"},
    ]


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


def real_time_rows(repeat: int) -> list[dict]:
    """Each demo two ways: ``simulate(setup)``, the reference loop (the set-up built outside
    the timing), and ``Scenario.simulate()``, what ``forcecontrol run`` does (build included;
    the compiled closed loop where the scenario's structure is carried)."""
    rows = []
    for name, target in TARGETS.items():
        sc = get_scenario(name)
        for how in ("simulate(setup)", "Scenario.simulate()"):
            def once():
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
    return rows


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
        loop = "" if r["loop"] == "reference" else ", the compiled closed loop"
        print(
            f"{r['scenario']} by {r['how']}: {r['real_time_factor']}x real time (target {r['target']}x, "
            f"{'met' if r['met'] else 'not met'}; {r['simulated_s']} s simulated in {r['wall_s']} s, "
            f"{r['substeps']} physics steps per control step{loop})"
        )


if __name__ == "__main__":
    main()
