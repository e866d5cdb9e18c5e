"""The matched quartic's probes of the P3R batch wait for each other without a number moving."""

import numpy as np

from p3rlib.arms.batch import _ConditionRows
from p3rlib.p3r import batch as batch_module
from p3rlib.p3r.scenario import Scenario
from p3rlib.studies.sensitivity import scaled

_PROBE_ENDS = _ConditionRows.probe_ends  # (before any test wraps it)
_WAIT = batch_module._Batch.PROBE_WAIT  # (before any test sets it)


def _runs(monkeypatch, wait):
    """A small sweep-like batch (three speeds, two ``t_in``) with probes that wait
    ``wait`` passes; its runs' arrays and the sizes of the probe_ends calls."""
    monkeypatch.setattr(batch_module._Batch, "PROBE_WAIT", wait)
    calls = []
    def counted(self, ends):
        calls.append(len(ends))
        return _PROBE_ENDS(self, ends)

    monkeypatch.setattr(_ConditionRows, "probe_ends", counted)
    # (three speeds close enough for their candidates to end a few passes apart)
    scs = [scaled(Scenario(t_in=t), f) for f in (1.0, 1.01, 1.02) for t in (0.1, 0.2)]
    runs = batch_module.simulate_batch(scs, "smooth", min_batch=1)
    return runs, calls


def test_waiting_probes_give_the_same_runs_in_fewer_calls(monkeypatch):
    assert _WAIT > 0
    at_once, few = _runs(monkeypatch, 0)
    waited, many = _runs(monkeypatch, _WAIT)
    assert sum(few) == sum(many) > 0  # every probe goes through, once
    assert len(many) < len(few)
    for a, b in zip(at_once, waited, strict=True):
        assert a.events() == b.events()
        for key in ("q", "qd", "monitor_rate", "closure"):
            np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
