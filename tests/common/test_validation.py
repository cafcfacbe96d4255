"""sharpfmu.common.validation: the shared input checks name the parameter and refuse what they must."""
import numpy as np
import pytest

from sharpfmu.common.validation import finite_array, finite_number, flag, index


def test_accepted_values_come_back_typed():
    assert finite_number("x", np.float32(0.5)) == 0.5 and type(finite_number("x", 2)) is float
    assert finite_number("x", 1e-300, positive=True) == 1e-300
    assert flag("f", np.bool_(True)) is True and index("i", np.int64(3), 4) == 3
    assert finite_array("a", [[1, 2, 3]], (None, 3)).dtype == float


@pytest.mark.parametrize("check, message", [
    (lambda: finite_number("rho", np.nan), "rho: expected a finite number, got nan"),
    (lambda: finite_number("rho", True), "rho: expected a finite number, got True"),
    (lambda: finite_number("rho", "1"), "rho: expected a finite number, got '1'"),
    (lambda: finite_number("dt", 0.0, positive=True), "dt: must be > 0, got 0.0"),
    (lambda: finite_number("dt", -np.inf, positive=True), "dt: expected a finite number"),
    (lambda: flag("gravity", 1), "gravity: expected true or false, got 1"),
    (lambda: index("node", 4, 4), r"node: expected an integer 0\.\.3, got 4"),
    (lambda: index("node", -1), "node: expected an integer >= 0, got -1"),
    (lambda: index("node", 1.0), "node: expected an integer >= 0, got 1.0"),
    (lambda: index("steps", True, minimum=1), "steps: expected an integer >= 1, got True"),
    (lambda: finite_array("R_a", [[1.0, np.inf, 0.0]], (None, 3)), "R_a: contains NaN or inf"),
    (lambda: finite_array("R_a", [1.0, 2.0], (None, 3)), r"R_a: expected shape \(None, 3\)"),
])
def test_bad_values_are_refused_by_name(check, message):
    with pytest.raises(ValueError, match=message):
        check()
