"""The exercise machinery of helpers.checks: the one line an error becomes."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

from helpers.checks import evaluate, lookup


def test_an_error_inside_a_library_names_the_students_line_not_the_librarys():
    """np.log on strings raises inside numpy: the hint points at the student's own line, not numpy's."""

    def uses_numpy_badly(state, force):
        return np.log(np.array(["a"] * 4))  # the student's line

    msg = evaluate("euler_step", uses_numpy_badly, lookup("euler_step")[1]).message
    assert msg.startswith("your function raised") and "the student's line" in msg, msg
    assert "site-packages" not in msg and "numpy" not in msg.split("(line")[-1], msg


def test_a_right_answer_that_warns_passes_with_nothing_on_stderr():
    """nbgrader scores a test cell that wrote to stderr as failed: a warning must not cost a right answer its point.

    Run in a fresh interpreter, where warnings go to stderr as they do in a kernel (pytest would catch them).
    """
    code = (
        "import warnings, numpy as np\n"
        "from helpers.checks import exercise, lookup\n"
        "reference = lookup('euler_step')[0]\n"
        "def noisy(state, force):\n"
        "    warnings.warn('a warning from the student code', UserWarning, stacklevel=1)\n"
        "    np.log(np.zeros(1))  # numpy's divide-by-zero RuntimeWarning\n"
        "    return reference(state, force)\n"
        "assert exercise('euler_step', noisy) is noisy\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "PG_STRICT"}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "" and "[ok] euler_step" in proc.stdout, proc.stderr
