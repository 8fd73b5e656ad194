"""The record of a run: one row per control instant, allocated before the run, assembled
into a :class:`~forcecontrol.sim.result.Result` (whole, or up to the event that ended it)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Mapping, Sequence, cast

import numpy as np

from ..control.signals import Observation, Reference
from .result import Column, Result

if TYPE_CHECKING:  # pragma: no cover
    from ..control.base import Controller
    from .plant import PlantInterface, Terms

_JOINT_UNITS = {"q": "rad", "qd": "rad/s", "tau_cmd": "N m", "tau_applied": "N m"}
_XYZ = ("x", "y", "z")
_WRENCH = ("fx", "fy", "fz", "mx", "my", "mz")
_F64 = np.dtype(float)


def logged_columns(plant: "PlantInterface", n: int, log_frames: Sequence[str], force_sensors: int, accelerometers: int,
                   internals: Mapping[str, Any]) -> int:
    """The number of float columns a run logs: t, q, q̇, the two torques, the references,
    each logged frame's position and quaternion, each contact's and constraint's wrench
    (and violation), each sensor's reading and the controller's internals (as they are
    before the run)."""
    cols = 1 + 4 * n + 3 + 6 + 7 * len(tuple(log_frames)) + 6 * len(plant.contacts)
    cols += sum(6 + c.rows for c in plant.constraints) + 6 * force_sensors + 3 * accelerometers
    try:
        cols += sum(int(np.size(v)) for v in internals.values())
    except Exception:  # noqa: BLE001 - an estimate: a controller's internals before reset may not exist
        pass
    return cols


class RunLog:
    """Preallocated logs of ``steps`` control instants of period ``dt`` [s].

    Columns: q, qd, tau_cmd (the controller's command), tau_applied (the actuators' output
    during the step that follows), p_d and h_d (the reference), ``p_<f>``/``quat_<f>`` of
    each frame of ``log_frames`` (in W), ``h_true_<c>`` of each contact and constraint (the
    wrench the robot exerts, in W), ``phi_<c>`` (a constraint's violation), ``h_meas_<s>``
    and ``a_meas_<s>`` (the sensors' readings) and ``ctrl.<name>`` (the controller's
    internals, zero-padded before a name first appears).
    """

    def __init__(self, plant: "PlantInterface", steps: int, dt: float, log_frames: Sequence[str],
                 force_sensors: Sequence[str], accelerometers: Sequence[str]) -> None:
        n = plant.robot.nq
        self.plant = plant
        self.t = np.arange(steps) * dt
        self.log_frames = tuple(log_frames)
        self.rows = 0  # rows filled
        log = {name: np.zeros((steps, n)) for name in _JOINT_UNITS}
        log["p_d"], log["h_d"] = np.zeros((steps, 3)), np.zeros((steps, 6))
        for f in self.log_frames:
            log[f"p_{f}"], log[f"quat_{f}"] = np.zeros((steps, 3)), np.zeros((steps, 4))
        for c in plant.contacts:
            log[f"h_true_{c.name}"] = np.zeros((steps, 6))
        for rc in plant.constraints:
            log[f"h_true_{rc.name}"] = np.zeros((steps, 6))
            log[f"phi_{rc.name}"] = np.zeros((steps, rc.rows))
        for s in force_sensors:
            log[f"h_meas_{s}"] = np.zeros((steps, 6))
        for s in accelerometers:
            log[f"a_meas_{s}"] = np.zeros((steps, 3))
        self.log = log
        # each logged frame's orientation matrix, row by row; its quaternion is formed for the
        # whole run at once when the Result is assembled (:func:`_quats_from_matrices`)
        self._R = {f: np.zeros((steps, 3, 3)) for f in self.log_frames}
        # the controller's internals, each name in the order it first appears: name → [rows
        # (steps, width), rows filled, the flat column of a width of one or None, the row's
        # shape (width,)] written in place while every value of the name has one width (the
        # common case), else name → its list of rows (_ragged)
        self.steps = steps
        self._names: dict[str, None] = {}
        self._dense: dict[str, list] = {}
        self._ragged: dict[str, list[np.ndarray]] = {}
        # the arrays each row writes into, looked up once (record() runs every control step)
        self._frame_logs = tuple((f, log[f"p_{f}"], self._R[f]) for f in self.log_frames)
        self._contact_logs = tuple(log[f"h_true_{c.name}"] for c in plant.contacts)
        # each constraint's wrench, its violation's rows, their number and, for one row, its flat column
        self._constraint_logs = tuple((log[f"h_true_{rc.name}"], log[f"phi_{rc.name}"], rc.rows,
                                       log[f"phi_{rc.name}"].reshape(-1) if rc.rows == 1 else None)
                                      for rc in plant.constraints)
        self._joint_logs = (log["q"], log["qd"], log["tau_cmd"], log["tau_applied"], log["p_d"], log["h_d"])
        # one joint: each joint row is one float, written into the flat column as such (a row
        # of one written as an array costs about three times as much)
        self._joint_columns = tuple(log[name].reshape(-1) for name in _JOINT_UNITS) if n == 1 else None
        self._reading_logs = {name: log[f"h_meas_{name}"] for name in force_sensors}
        self._reading_logs.update({name: log[f"a_meas_{name}"] for name in accelerometers})

    def record(self, k: int, q: np.ndarray, qd: np.ndarray, tau_cmd: np.ndarray, tau_applied: np.ndarray,
               ref: Reference, terms: "Terms", constraint_wrenches: np.ndarray, obs: Observation,
               internals: Mapping[str, Any]) -> None:
        """Row ``k``: the true state, the torques, the reference, the frames, the true
        wrenches, the readings and the controller's internals at that instant."""
        st = terms.state
        lq, lqd, ltc, lta, lpd, lhd = self._joint_logs
        if self._joint_columns is not None:
            cq, cqd, ctc, cta = self._joint_columns
            cq[k], cqd[k], ctc[k], cta[k] = q.item(), qd.item(), tau_cmd.item(), tau_applied.item()
        else:
            lq[k], lqd[k], ltc[k], lta[k] = q, qd, tau_cmd, tau_applied
        lpd[k], lhd[k] = ref.p_d, ref.h_d
        for f, lp, lR in self._frame_logs:
            fs = st.frames[f]
            lp[k] = fs.p
            lR[k] = fs.R
        for i, lh in enumerate(self._contact_logs):
            lh[k] = terms.wrenches[i]
        j = 0
        for i, (lh, lphi, rows, phi_column) in enumerate(self._constraint_logs):
            lh[k] = constraint_wrenches[i]
            if phi_column is not None:
                phi_column[k] = terms.phi[j]
            else:
                lphi[k] = terms.phi[j : j + rows]
            j += rows
        readings = self._reading_logs
        for name, w in obs.wrenches.items():
            readings[name][k] = w
        for name, a in obs.accelerations.items():
            readings[name][k] = a
        dense = self._dense
        for name, val in internals.items():
            slot = dense.get(name)
            if slot is not None and type(val) is np.ndarray and val.dtype is _F64 and val.shape == slot[3]:
                # the common case: the row in place (the floats of np.array(val, dtype=float)); a
                # row of one as its float (a float64 array whose dtype is another object, or
                # of another shape, takes _record_internal: the same floats, found slower)
                if slot[2] is None:
                    slot[0][slot[1]] = val
                else:
                    slot[2][slot[1]] = val.item()
                slot[1] += 1
            else:
                self._record_internal(k, name, val)
        self.rows = k + 1

    def _record_internal(self, k: int, name: str, val: Any) -> None:
        """The controller's internal ``name`` at row k, given anew or in another width than
        its rows so far. Each name's values fill its rows in order, the first at the row
        where the name first appears (zeros before it); a name whose widths differ keeps a
        list of its rows, zero-padded to the widest when the Result is assembled."""
        row = np.array(val, dtype=float).ravel()
        slot = self._dense.get(name)
        past = self._ragged.get(name)
        if slot is None and past is None:  # first given at row k: zeros before it
            self._names[name] = None
            rows = np.zeros((self.steps, row.size))
            slot = self._dense[name] = [rows, k, rows.reshape(-1) if row.size == 1 else None, (row.size,)]
        if slot is not None and row.size == slot[0].shape[1]:
            slot[0][slot[1]] = row
            slot[1] += 1
            return
        if slot is not None:  # another width: its rows so far become a list
            rows, filled, _, _ = self._dense.pop(name)
            past = self._ragged[name] = list(rows[:filled])
        cast(list, past).append(row)

    def result(self, stop: dict | None, metadata: dict[str, Any], ctrl: "Controller") -> Result:
        """The Result of the rows filled (all of them for a complete run) with ``stop``
        (None, or the event that ended the run) and ``metadata`` (the run's, completed here
        with the joint limits' record and the controller's safety report)."""
        rows, plant = self.rows, self.plant
        for f in self.log_frames:  # the quaternions of the rows filled
            self.log[f"quat_{f}"][:rows] = _quats_from_matrices(self._R[f][:rows])
        part = self.log if rows == len(self.t) else {name: values[:rows] for name, values in self.log.items()}
        cols = _columns(part, plant.robot.nq)
        for name in self._names:
            if name in self._dense:  # rows of one width, zeros where none was given
                arr = self._dense[name][0][:rows]
                cols[f"ctrl.{name}"] = Column(arr, "", tuple(str(i) for i in range(arr.shape[1])))
                continue
            vals = self._ragged[name][:rows]
            sizes = [r.size for r in vals]
            width = max(sizes, default=0)
            if rows and sizes.count(width) == rows:  # every row as wide: stacked at once
                arr = np.array(vals, dtype=float).reshape(rows, width)
            else:  # rows narrower than the widest, zero-padded
                arr = np.zeros((rows, width))
                for i, r in enumerate(vals):
                    arr[i, : r.size] = r
            cols[f"ctrl.{name}"] = Column(arr, "", tuple(str(i) for i in range(width)))
        meta = dict(metadata)
        meta["joint_limits"] = plant.joint_limit_metadata(part["q"])
        meta["joint_speeds"] = joint_speed_record(plant.robot.qd_limits, part["qd"])
        safety = getattr(ctrl, "safety", None)
        if safety is not None and callable(getattr(safety, "report", None)):
            meta["safety"] = safety.report()
        if stop is not None:
            meta["stop"] = dict(stop)
        return Result(t=self.t[:rows], columns=cols, metadata=meta, stop=None if stop is None else dict(stop))


def joint_speed_record(limits: np.ndarray, qd_log: np.ndarray) -> dict:
    """What a run's joint speeds did against the robot's speed limits (the datasheet's
    |q̇_i| limits, ``RobotModel.qd_limits`` [rad/s or m/s]; the simulation does not enforce
    them, it records them): per joint ``max_speed`` (largest logged |q̇_i|), ``steps_over``
    (control steps above the limit), and ``exceeded`` (some joint was above its limit).
    qd_log (T, n)."""
    lim = np.asarray(limits, dtype=float).ravel()
    qd = np.abs(np.asarray(qd_log, dtype=float).reshape(-1, lim.size))
    over = qd > lim
    return {"limits": lim.tolist(),
            "max_speed": (qd.max(axis=0) if qd.size else np.zeros(lim.size)).tolist(),
            "steps_over": over.sum(axis=0).astype(int).tolist(),
            "exceeded": bool(over.any())}


def _quats_from_matrices(R: np.ndarray) -> np.ndarray:
    """(T, 4) unit quaternions (w, x, y, z), w ≥ 0, of the rotation matrices R (T, 3, 3) by
    Shepperd's method, branch for branch and operation for operation as
    :func:`~forcecontrol.spatial.quat_from_matrix` forms each one (so the same floats): of
    4w², 4x², 4y², 4z² the largest is square-rooted, the other three components follow from
    the off-diagonal sums and differences, and the four are divided by their norm."""
    r00, r01, r02 = R[:, 0, 0], R[:, 0, 1], R[:, 0, 2]
    r10, r11, r12 = R[:, 1, 0], R[:, 1, 1], R[:, 1, 2]
    r20, r21, r22 = R[:, 2, 0], R[:, 2, 1], R[:, 2, 2]
    t = r00 + r11 + r22
    on_w = (t >= r00) & (t >= r11) & (t >= r22)
    on_x = ~on_w & (r00 >= r11) & (r00 >= r22)
    on_y = ~on_w & ~on_x & (r11 >= r22)
    on_z = ~(on_w | on_x | on_y)
    out = np.empty((len(t), 4))
    with np.errstate(divide="ignore", invalid="ignore"):  # a branch's rows are kept only where it applies
        w = 0.5 * np.sqrt(np.maximum(1.0 + t, 0.0))
        f = 0.25 / w
        branch_w = (w, (r21 - r12) * f, (r02 - r20) * f, (r10 - r01) * f)
        x = 0.5 * np.sqrt(np.maximum(1.0 + r00 - r11 - r22, 0.0))
        f = 0.25 / x
        branch_x = ((r21 - r12) * f, x, (r01 + r10) * f, (r02 + r20) * f)
        y = 0.5 * np.sqrt(np.maximum(1.0 - r00 + r11 - r22, 0.0))
        f = 0.25 / y
        branch_y = ((r02 - r20) * f, (r01 + r10) * f, y, (r12 + r21) * f)
        z = 0.5 * np.sqrt(np.maximum(1.0 - r00 - r11 + r22, 0.0))
        f = 0.25 / z
        branch_z = ((r10 - r01) * f, (r02 + r20) * f, (r12 + r21) * f, z)
    for mask, branch in ((on_w, branch_w), (on_x, branch_x), (on_y, branch_y), (on_z, branch_z)):
        for i in range(4):
            out[mask, i] = branch[i][mask]
    W, X, Y, Z = out.T
    n = np.sqrt(W * W + X * X + Y * Y + Z * Z)  # 1 for an exact rotation
    n = np.where(W < 0.0, -n, n)
    return out / n[:, None]


def _columns(log: dict[str, np.ndarray], n: int) -> dict[str, Column]:
    """Each log as a Column with its unit and component labels."""
    joints = tuple(f"q{i + 1}" for i in range(n))
    cols = {}
    for name, values in log.items():
        if name in _JOINT_UNITS:
            unit, labels = _JOINT_UNITS[name], joints
        elif name.startswith("p_"):
            unit, labels = "m", _XYZ
        elif name.startswith("quat_"):
            unit, labels = "1", ("w", "x", "y", "z")
        elif name.startswith("h_"):
            unit, labels = "N, N m", _WRENCH
        elif name.startswith("a_meas_"):
            unit, labels = "m/s^2", _XYZ
        elif name.startswith("phi_"):
            unit, labels = "m", tuple(str(i) for i in range(values.shape[1]))
        else:  # pragma: no cover - every logged name is listed above
            raise AssertionError(name)
        cols[name] = Column(values, unit, labels)
    return cols


__all__ = ["RunLog", "logged_columns"]
