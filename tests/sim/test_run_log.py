"""RunLog: the logged frames' quaternions, formed for the whole run at once, are the ones
quat_from_matrix forms matrix by matrix (the same floats, in each of Shepperd's branches)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from forcecontrol.sim.run_log import _quats_from_matrices
from forcecontrol.spatial import quat_from_matrix


def test_quaternions_of_a_run_are_quat_from_matrix_of_each_row_to_the_bit():
    R = Rotation.random(400, random_state=3).as_matrix()
    # rotations by π about x, y, z and the identity: each of the four branches on its own,
    # and ties between diagonal entries
    R = np.concatenate([R, [np.eye(3), np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]),
                            np.diag([-1.0, -1.0, 1.0])]])
    got = _quats_from_matrices(R)
    want = np.array([quat_from_matrix(r) for r in R])
    assert np.array_equal(got, want) and np.array_equal(np.signbit(got), np.signbit(want))
    diag = np.einsum("kii->ki", R)
    t = diag.sum(axis=1)
    on_w = np.all(t[:, None] >= diag, axis=1)
    assert on_w.any() and (~on_w).sum() >= 50  # the w branch and the others each exercised
    assert _quats_from_matrices(R[:0]).shape == (0, 4)
