import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def robot():
    from flexchaos.models import load_model
    return load_model("controllable_robot")


@pytest.fixture(scope="session")
def cantilever():
    from flexchaos.models import load_model
    return load_model("cantilever")


@pytest.fixture(scope="session")
def fe_robot(robot):
    from flexchaos.backends import create
    return create("fe", robot)
