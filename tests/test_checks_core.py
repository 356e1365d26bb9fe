"""The exercise machinery of helpers.checks: the one line an error becomes."""

from __future__ import annotations

import numpy as np

from helpers.checks import evaluate, lookup


def test_an_error_inside_a_library_names_the_students_line_not_the_librarys():
    """np.log on strings raises inside numpy: the hint points at the student's own line, not numpy's."""

    def uses_numpy_badly(state, force):
        return np.log(np.array(["a"] * 4))  # the student's line

    msg = evaluate("euler_step", uses_numpy_badly, lookup("euler_step")[1]).message
    assert msg.startswith("your function raised") and "the student's line" in msg, msg
    assert "site-packages" not in msg and "numpy" not in msg.split("(line")[-1], msg
