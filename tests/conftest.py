import pytest
from helpers import fitted_order


@pytest.fixture
def order():
    """The observed-convergence-order estimator (tests/helpers.py: rodopt's fitted_order,
    after asserting that every error is finite and nonzero)."""
    return fitted_order
