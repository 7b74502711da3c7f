import numpy as np
import pytest


def fitted_order(Ns, errors) -> float:
    """Observed convergence order: minus the log-log slope of error against N."""
    return -float(np.polyfit(np.log(np.asarray(Ns, float)), np.log(np.asarray(errors, float)), 1)[0])


@pytest.fixture
def order():
    return fitted_order
