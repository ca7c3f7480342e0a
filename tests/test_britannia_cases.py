"""The Britannia cases' default run length: long enough for the pile's first lateral period."""

import numpy as np
import pytest

from scenarios import britannia as B


@pytest.mark.parametrize("penetration", [40.0, 50.5])
@pytest.mark.parametrize("K", [0.214e9, 2.1e9, 2.1e12])
def test_default_stop_covers_the_first_lateral_period(penetration, K):
    """The period is the pile's own eigenproblem with the contact linearised; the default run
    reaches past it by less than the 0.1 s rounding, and never falls under 1 s."""
    period = float(B.lateral_period(penetration, K)[0])
    stop = B.SCENARIO.stop(penetration=penetration, K=K)
    assert stop >= period and stop >= B.MIN_STOP
    assert stop - max(period, B.MIN_STOP) < 0.1 + 1e-9
    assert abs(stop / B.SCENARIO.step - round(stop / B.SCENARIO.step)) < 1e-6  # a whole number of steps


def test_period_falls_as_the_contact_stiffens_and_the_pile_is_driven_deeper():
    """A stiffer contact and a shorter free length both shorten the first period."""
    T = [float(B.lateral_period(40.0, K)[0]) for K in (0.21e9, 2.1e9, 21e9, 210e9)]
    assert np.all(np.diff(T) < 0)
    assert float(B.lateral_period(50.5, 0.214e9)[0]) < float(B.lateral_period(40.0, 0.214e9)[0])
