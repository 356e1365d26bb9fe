"""Test-suite settings shared by tests/ and the notebooks nbmake executes.

The notebooks' kernels inherit this process's environment, so setting the
variables here is how every notebook under test runs in fast mode, and how the
solved notebooks (notebooks/solutions/) run with strict exercise checks.
"""

import os

import pytest

os.environ.setdefault("PG_MODE", "fast")


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item: pytest.Item) -> None:
    # A notebook kernel starts inside the test, so it sees the value set here.
    if item.path.suffix == ".ipynb":
        if item.path.parent.name == "solutions":
            os.environ["PG_STRICT"] = "1"
        else:
            os.environ.pop("PG_STRICT", None)
