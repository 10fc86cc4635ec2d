"""TensionResult's cheap constructor gives the same frozen instance as the dataclass's own."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest

from cdpr.errors import InfeasibleTensionError
from cdpr.tensions import TensionResult


@pytest.mark.parametrize("feasible", [True, False])
def test_fast_constructor_equals_the_dataclass(feasible):
    t = np.array([1.0, 2.0, 3.0])
    args = (t, feasible, "" if feasible else "bound 0 (c0) ...", 1e-12, 0.0, 0.5, "exact",
            "min-norm", 1e-5)
    ref, fast = TensionResult(*args), TensionResult._fast(*args)
    assert type(fast) is TensionResult
    assert repr(fast) == repr(ref)
    assert fast.tensions is t and dataclasses.astuple(fast)[1:] == dataclasses.astuple(ref)[1:]
    assert [f.name for f in dataclasses.fields(fast)] == list(vars(fast))
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.feasible = not feasible
    assert repr(pickle.loads(pickle.dumps(fast))) == repr(ref)
    assert repr(dataclasses.replace(fast, margin=1.0)) == repr(dataclasses.replace(ref, margin=1.0))
    if feasible:
        assert fast.require() is fast
    else:
        with pytest.raises(InfeasibleTensionError):
            fast.require()
