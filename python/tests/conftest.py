# The suite runs against the module built into build/python (ctest sets
# PYTHONPATH and KR210_TWIN_SOURCE, the source tree the test files are in).
import os
import pathlib

import pytest


@pytest.fixture(scope="session")
def source():
    return pathlib.Path(os.environ.get("KR210_TWIN_SOURCE", pathlib.Path(__file__).resolve().parents[2]))
