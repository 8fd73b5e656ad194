"""The shared validation helpers name the field for text and ragged input."""

from __future__ import annotations

import pytest

from forcecontrol._validation import as_matrix, as_vector, gain_matrix
from forcecontrol.errors import ConfigError


@pytest.mark.parametrize("check", [
    lambda v: as_vector(v, 3, "q0"),
    lambda v: as_matrix(v, (2, 2), "q0"),
    lambda v: gain_matrix(v, 3, "q0"),
])
@pytest.mark.parametrize("value", ["hello", [[1, 2], [3]], {"a": 1}])
def test_text_and_ragged_values_are_config_errors_naming_the_field(check, value) -> None:
    with pytest.raises(ConfigError, match=r"^q0: expected "):
        check(value)


def test_a_non_finite_gain_or_matrix_is_refused_with_the_value_given():
    import numpy as np

    with pytest.raises(ConfigError, match=r"^K_P: expected finite values, got nan$"):
        gain_matrix(float("nan"), 3, "K_P")
    with pytest.raises(ConfigError, match=r"^K_P: expected finite values, got \[1\.0, inf\]$"):
        gain_matrix([1.0, np.inf], 2, "K_P")
    with pytest.raises(ConfigError, match=r"^R: expected finite values, got \[\[1\.0, nan\]\]$"):
        as_matrix([[1.0, np.nan]], (1, 2), "R")
