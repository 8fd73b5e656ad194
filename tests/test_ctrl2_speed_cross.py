"""``spatial.cross`` on the rolled components is ``np.cross``, bit for bit, on every shape it
takes: vectors, rows of vectors, each broadcast against the other, and strided views."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.spatial import cross

RNG = np.random.default_rng(2416)


def _wide(*shape):
    """Random floats over many magnitudes (so that products round differently)."""
    return RNG.normal(size=shape) * 10.0 ** RNG.uniform(-8, 8, size=shape)


CASES = {
    "(3,) x (3,)": lambda: (_wide(3), _wide(3)),
    "(3,) x (k, 3)": lambda: (_wide(3), _wide(5, 3)),
    "(k, 3) x (3,)": lambda: (_wide(4, 3), _wide(3)),
    "(k, 3) x (k, 3)": lambda: (_wide(6, 3), _wide(6, 3)),
    "(k, 1, 3) x (m, 3)": lambda: (_wide(2, 1, 3), _wide(4, 3)),
    "strided views": lambda: (_wide(3, 4).T, _wide(4, 6)[:, ::2]),
}


@pytest.mark.parametrize("case", list(CASES))
def test_cross_is_numpy_cross_bit_for_bit(case):
    for _ in range(50):
        a, b = CASES[case]()
        got, expected = cross(a, b), np.cross(a, b)
        assert got.shape == expected.shape and got.dtype == expected.dtype
        assert np.array_equal(got, expected)


def test_cross_of_the_axes_is_the_right_handed_triad():
    x, y, z = np.eye(3)
    assert np.array_equal(cross(x, y), z) and np.array_equal(cross(y, z), x) and np.array_equal(cross(z, x), y)
    assert np.array_equal(cross(np.eye(3), y), [z, np.zeros(3), -x])
