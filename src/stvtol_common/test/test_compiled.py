"""A kernel called through its compiled specialisation (stvtol_common.compiled.Specialised)."""

from __future__ import annotations

import numpy as np
from numba import njit

from stvtol_common.compiled import Specialised


@njit
def _scaled_sum(values, factor):
    total = 0.0
    for value in values:
        total += value * factor
    return total


def test_calls_go_to_the_specialisation_after_the_first_and_give_the_dispatchers_results():
    values = np.arange(5.0)
    call = Specialised(_scaled_sum)
    assert not call.specialised
    assert call(values, 2.0) == _scaled_sum(values, 2.0) == 20.0
    assert call.specialised  # found from the first call's arguments
    assert call(values * 3, 0.5) == _scaled_sum(values * 3, 0.5)
    call.forget()
    assert not call.specialised
    assert call(values, 1.0) == 10.0 and call.specialised  # looked up again


def test_without_a_compiled_specialisation_it_keeps_the_dispatcher():
    def plain(a: float, b: float) -> float:  # not a Numba dispatcher: no overloads
        return a + b

    call = Specialised(plain)
    assert call(1.0, 2.0) == 3.0 and call(2.0, 2.0) == 4.0
    assert not call.specialised
