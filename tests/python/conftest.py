import os
import sys

import numpy as np
import pytest
from hypothesis import settings

sys.path.insert(0, os.path.dirname(__file__))

import qdmp  # noqa: E402

# The property tests draw the same examples in every run (make test, CI), so
# that a red run names a bug rather than a seed; QDMP_HYPOTHESIS=explore draws
# new ones each run, to look for more.
settings.register_profile("repeatable", derandomize=True)
settings.register_profile("explore", derandomize=False, max_examples=1000)
settings.load_profile(os.environ.get("QDMP_HYPOTHESIS", "repeatable"))

PAPER_Q0 = np.array([-0.0092, -0.7126, 0.7015, 0.0090])
PAPER_QG = np.array([0.8104, 0.3364, 0.2141, 0.4293])
FIG6_GOAL = np.array([0.3635, 0.6599, -0.5918, 0.2867])
CASE2_GOAL = np.array([0.7442, 0.5414, -0.0343, 0.3897])


@pytest.fixture(scope="session")
def demo():
    return qdmp.default_demo()


@pytest.fixture(scope="session")
def small_demo():
    return qdmp.default_demo(samples=201)
