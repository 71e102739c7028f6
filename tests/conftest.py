import numpy as np
import pytest

import adsc_control as ac


@pytest.fixture(scope="session")
def case1():
    return ac.paper_case(1)


@pytest.fixture(scope="session")
def case1_response(case1):
    """Case 1 at the paper's parameters, default tolerances."""
    return case1.simulate()


@pytest.fixture(scope="session")
def responses(case1_response):
    """Each case's default response, keyed by case number."""
    return {1: case1_response, 2: ac.paper_case(2).simulate(),
            3: ac.paper_case(3).simulate()}


def signal(response, name):
    """One named output of a TimeResponseData as a 1-D array."""
    return np.asarray(response.outputs[response.output_labels.index(name)])
