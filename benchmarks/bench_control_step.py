"""One control step of impedance control on the Panda (Siciliano & Villani 2000, eqs 41–45),
against its floor measured in the same run: the same law written in lean numpy on the same
Pinocchio calls.

Candidates, interleaved in one process (``_interleave.py``), medians of per-call times:

- ``step``: ``ImpedanceControl.step`` (safety screen and limits, the robot's state, the law);
- ``compute``: the law alone (``ImpedanceControl.compute``: state + law, no safety layer);
- ``compiled step``, ``compiled compute``: the same with ``compiled = True`` (the law in
  one numba kernel on Pinocchio's arrays; checked equal to 1e-12 before timing), where
  numba is installed;
- ``lean floor``: the same torque in lean numpy (checked equal to 1e-9 before timing);
- ``state``: ``PinocchioRobot.state`` with the tool frame (M, τ_bias, g, pose, J, J̇q̇,
  twist: read-only copies, a state that can be kept);
- ``control state``: ``PinocchioRobot.control_state``, the same numbers without copies or
  read-only flags (what ``compute`` reads);
- ``pin calls``: the Pinocchio calls alone that the state needs (``computeAllTerms`` and
  the frame's placement, Jacobian and classical acceleration).

Each figure is printed with its ratio to its floor (step and compute to the lean floor,
the states to the Pinocchio calls): the machine's speed cancels in the ratio.

Run: ``python benchmarks/bench_control_step.py`` (single-threaded BLAS).
"""

from __future__ import annotations

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
from scipy.linalg import lapack  # noqa: E402

from _interleave import interleaved_medians  # noqa: E402
from forcecontrol.control import ImpedanceControl, Reference  # noqa: E402
from forcecontrol.control.signals import Observation  # noqa: E402
from forcecontrol.robots import panda  # noqa: E402
from forcecontrol.robots.compiled import AVAILABLE as NUMBA_AVAILABLE  # noqa: E402

FRAME = "panda_hand_tcp"
GAINS = dict(K_Mp=2.0, K_Dp=200.0, K_Pp=1000.0, K_Mo=0.2, K_Do=8.0, K_Po=40.0)
NULL_STIFFNESS, NULL_DAMPING = 25.0, 10.0


def lean_impedance(robot, ref: Reference):
    """The law of ``ImpedanceControl`` (quaternion orientation, all six rows, pseudo-inverse
    with the null-space posture term) in plain numpy on raw Pinocchio calls."""
    model, data = robot.model, robot.data
    fid = robot.frame_id(FRAME)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    K_M_inv = np.diag(1.0 / np.array([GAINS["K_Mp"]] * 3 + [GAINS["K_Mo"]] * 3))
    K_D = np.diag([GAINS["K_Dp"]] * 3 + [GAINS["K_Do"]] * 3)
    K_P = np.diag([GAINS["K_Pp"]] * 3 + [GAINS["K_Po"]] * 3)
    damping, q_null = robot.joint_damping, robot.q_home
    y_d = np.concatenate([ref.a_d, ref.wd_d])
    v_d = np.concatenate([ref.v_d, ref.w_d])
    p_d, R_d = np.asarray(ref.p_d, dtype=float), np.asarray(ref.R_d, dtype=float)

    def law(q: np.ndarray, qd: np.ndarray, h: np.ndarray) -> np.ndarray:
        pin.computeAllTerms(model, data, q, qd)
        oMf = pin.updateFramePlacement(model, data, fid)
        J = pin.getFrameJacobian(model, data, fid, lwa)
        Jdqd = pin.getFrameClassicalAcceleration(model, data, fid, lwa).vector
        R = oMf.rotation
        E = R_d @ R.T  # the quaternion of R_d R_eᵀ: its vector part is the error in W (eq. 22)
        w4 = 2.0 * math.sqrt(1.0 + E[0, 0] + E[1, 1] + E[2, 2])
        e = np.empty(6)
        e[:3] = p_d - oMf.translation
        e[3], e[4], e[5] = (E[2, 1] - E[1, 2]) / w4, (E[0, 2] - E[2, 0]) / w4, (E[1, 0] - E[0, 1]) / w4
        a = y_d + K_M_inv @ (K_D @ (v_d - J @ qd) + K_P @ e - h)
        q0dd = NULL_STIFFNESS * (q_null - q) - NULL_DAMPING * qd
        _, y, _ = lapack.dposv(J @ J.T, np.column_stack((a - Jdqd, J @ q0dd)))
        alpha = J.T @ (y[:, 0] - y[:, 1]) + q0dd
        return data.M @ alpha + data.nle + damping * qd + J.T @ h

    return law


def pin_calls(robot):
    model, data = robot.model, robot.data
    fid = robot.frame_id(FRAME)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

    def calls(q: np.ndarray, qd: np.ndarray) -> None:
        pin.computeAllTerms(model, data, q, qd)
        pin.updateFramePlacement(model, data, fid)
        pin.getFrameJacobian(model, data, fid, lwa)
        pin.getFrameClassicalAcceleration(model, data, fid, lwa)

    return calls


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=40)
    ap.add_argument("--batch", type=int, default=250)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    robot = panda()
    ctrl = ImpedanceControl(robot, FRAME, null_stiffness=NULL_STIFFNESS, null_damping=NULL_DAMPING, **GAINS)
    rng = np.random.default_rng(0)
    q = robot.q_home + rng.normal(0, 0.05, robot.nq)
    qd = rng.normal(0, 0.1, robot.nq)
    fs = robot.frame_state(q, qd, FRAME)
    ref = Reference(p_d=fs.p + 0.01, R_d=fs.R)
    h = np.array([0.0, 0.0, 10.0, 0.0, 0.0, 0.0])
    obs = Observation(0.0, q, qd, {"ft": h})
    ctrl.reset(obs)
    lean = lean_impedance(robot, ref)
    calls = pin_calls(robot)
    ours, floor = ctrl.compute(0.0, obs, ref), lean(q, qd, h)
    gap = float(np.max(np.abs(ours - floor)))
    if not gap <= 1e-9 * max(1.0, float(np.max(np.abs(floor)))):
        raise SystemExit(f"the lean floor is not the same law: |tau - tau_floor| = {gap:g} N m")
    frames = (FRAME,)
    candidates = {
        "step": lambda: ctrl.step(0.0, obs, ref),
        "compute": lambda: ctrl.compute(0.0, obs, ref),
    }
    if NUMBA_AVAILABLE:  # the compiled path too
        fast = ImpedanceControl(robot, FRAME, null_stiffness=NULL_STIFFNESS, null_damping=NULL_DAMPING, **GAINS)
        fast.compiled = True
        fast.reset(obs)
        gap_c = float(np.max(np.abs(fast.compute(0.0, obs, ref) - ours)))
        if not gap_c <= 1e-12 * max(1.0, float(np.max(np.abs(ours)))):
            raise SystemExit(f"the compiled law is not the numpy law: |tau_c - tau| = {gap_c:g} N m")
        candidates["compiled step"] = lambda: fast.step(0.0, obs, ref)
        candidates["compiled compute"] = lambda: fast.compute(0.0, obs, ref)
    candidates.update({
        "lean floor": lambda: lean(q, qd, h),
        "state": lambda: robot.state(q, qd, frames),
        "control state": lambda: robot.control_state(q, qd, frames),
        "pin calls": lambda: calls(q, qd),
    })
    res = interleaved_medians(candidates, rounds=args.rounds, batch=args.batch)
    floor_of = {"step": "lean floor", "compute": "lean floor", "compiled step": "lean floor",
                "compiled compute": "lean floor", "state": "pin calls", "control state": "pin calls"}
    rows = []
    for name, r in res.items():
        row = {"what": name, "median_us": round(r["median_us"], 2), "p99_us": round(r["p99_us"], 2)}
        if name in floor_of:
            row["ratio"] = round(r["median_us"] / res[floor_of[name]]["median_us"], 2)
            row["to"] = floor_of[name]
        rows.append(row)
    if args.json:
        print(json.dumps({"benchmark": "panda impedance control step", "rows": rows, "torque_gap_N_m": gap}))
        return
    print("Panda impedance step (S&V 2000, eqs 41-45), medians interleaved in one run")
    for row in rows:
        ratio = f"  = {row['ratio']:.2f} x {row['to']}" if "ratio" in row else ""
        print(f"  {row['what']:<16} {row['median_us']:7.2f} us (p99 {row['p99_us']:7.2f}){ratio}")


if __name__ == "__main__":
    main()
