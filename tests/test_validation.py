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
