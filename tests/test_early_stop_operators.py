"""Early decisions of every operator (``decide``) against the full record: a requirement
decided on the first k samples of a signal gets, evaluated on those k samples as a stopped
run is, the verdict of the whole signal, and the margin the decision claims: the same
(FINAL), at least the full one (UPPER: a minimum over time can only decrease), at most
(LOWER). Signals are random walks and bursts, cut into chunks as the master delivers them."""

import numpy as np
import pytest

from verifier.log.data import Event, Signal
from verifier.master.status import RunStatus
from verifier.requirements.evaluate import decide_requirement, evaluate_requirement
from verifier.requirements.loader import requirement_file_from_text
from verifier.requirements.operators.base import FINAL, LOWER, UPPER
from verifier.requirements.signals import SignalCatalog, SignalInfo

REQ = """id: decide
title: early decisions
source: test
scenario: {duration: 4 s, step: 10 ms}
requirements:
  - id: always
    text: t
    always: {signal: a.y, abs: true, below: 1.5 m}
  - id: always-until
    text: t
    always: {signal: a.y, band: 1.2 m, target: 0 m, until: 1.5 s}
  - id: never
    text: t
    never: {signal: a.y, above: 1.3 m, from: 0.5 s}
  - id: tracks
    text: t
    tracks: {signal: a.y, reference: a.r, tolerance: 0.4 m, lag: 0.3 s}
  - id: tracks-until
    text: t
    tracks: {signal: a.y, reference: a.r, tolerance: 0.6 m, lag: 0.2 s, until: 2 s}
  - id: settles
    text: t
    settles: {signal: a.y, target: 0 m, band: 0.5 m, within: 1 s}
  - id: eventually
    text: t
    eventually: {signal: a.y, target: 0 m, band: 0.3 m, within: 1.5 s, hold: 0.4 s}
  - id: eventually-now
    text: t
    eventually: {signal: a.y, below: 0.8 m, within: 2 s}
  - id: no-event
    text: t
    no_event: {signal: a.flag}
  - id: no-event-until
    text: t
    no_event: {signal: a.flag, until: 1 s}
"""

CATALOG = SignalCatalog({"a.y": SignalInfo("a.y", "m"), "a.r": SignalInfo("a.r", "m"),
                         "a.flag": SignalInfo("a.flag", "", "Boolean")})
RF = requirement_file_from_text(REQ, "decide.yaml").bind(CATALOG)
STEP, START, STOP, CHUNK = 0.01, 0.0, 4.0, 17
RANK = {None: 0, UPPER: 1, LOWER: 1, FINAL: 2}


def _signals(seed: int):
    rng = np.random.default_rng(seed)
    t = np.arange(401) * STEP
    y = np.cumsum(rng.normal(0.0, 0.08, len(t))) * rng.choice([0.3, 1.0, 2.0])
    if rng.random() < 0.5:   # a burst somewhere
        k = rng.integers(0, len(t) - 20)
        y[k:k + 20] += rng.choice([-2.0, 2.0])
    if rng.random() < 0.15:   # a NaN from the FMU
        y[rng.integers(0, len(t))] = np.nan
    r = np.sin(t) * rng.random()
    flag = np.zeros(len(t), dtype=bool)
    if rng.random() < 0.5:
        flag[rng.integers(0, len(t)):] = True
    return {"a.y": Signal(t, y, "m"), "a.r": Signal(t, r, "m"),
            "a.flag": Signal(t, flag, "", type="Boolean")}


def _prefix(signals, k):
    return {n: Signal(s.t[:k], s.values[:k], s.unit, type=s.type) for n, s in signals.items()}


def _evaluate(req, signals, status=RunStatus.COMPLETED, decided=None):
    return evaluate_requirement(req, signals, [], start=START, stop=STOP, step=STEP,
                                status=status, decided=decided)


@pytest.mark.parametrize("seed", range(40))
def test_a_decision_on_a_prefix_holds_for_the_whole_record(seed):
    full = _signals(seed)
    for req in RF.requirements:
        truth = _evaluate(req, full)
        decision = None
        for k0 in range(0, 401, CHUNK):
            k = min(k0 + CHUNK, 401)
            d = decide_requirement(req, _prefix(full, k), [], k0, start=START, stop=STOP)
            if d is not None and RANK[d] >= RANK[decision]:
                decision = d
            if decision is None:
                continue
            # the stopped run holds one point more than the judge saw (the master's last)
            cut = _evaluate(req, _prefix(full, min(k + 1, 401)), RunStatus.DECIDED, decision)
            assert cut.passed == truth.passed, (req.id, k, decision)
            if decision == FINAL:
                assert (cut.margin, cut.worst_time) == (truth.margin, truth.worst_time), \
                    (req.id, k)
            elif cut.margin is not None and truth.margin is not None:
                if decision == UPPER:
                    assert not truth.passed and cut.margin >= truth.margin, (req.id, k)
                else:
                    assert truth.passed and cut.margin <= truth.margin, (req.id, k)
            assert "stopped early" in cut.message


def test_every_kind_of_decision_is_reached_by_the_signals_above():
    """The property above is not vacuous: each operator decides, and in each way it can."""
    seen = {r.id: set() for r in RF.requirements}
    for seed in range(40):
        full = _signals(seed)
        for req in RF.requirements:
            for k in range(CHUNK, 402, CHUNK):
                d = decide_requirement(req, _prefix(full, k), [], k - CHUNK, start=START,
                                       stop=STOP)
                if d is not None:
                    seen[req.id].add(d)
    assert seen["always"] >= {UPPER, FINAL}          # violated; a NaN
    assert seen["always-until"] >= {FINAL}
    assert seen["never"] >= {UPPER}
    assert seen["tracks"] >= {UPPER}
    assert seen["tracks-until"] >= {FINAL}
    assert seen["settles"] >= {UPPER}
    assert seen["eventually"] >= {FINAL}
    assert seen["eventually-now"] >= {LOWER, FINAL}
    assert seen["no-event"] == {FINAL} and seen["no-event-until"] == {FINAL}


def test_a_recorded_event_decides_no_event_and_nothing_decides_a_pending_bound():
    t = np.arange(101) * STEP
    quiet = {"a.y": Signal(t, np.zeros(101), "m"), "a.r": Signal(t, np.zeros(101), "m"),
             "a.flag": Signal(t, np.zeros(101, dtype=bool), "", type="Boolean")}
    by_id = {r.id: r for r in RF.requirements}
    assert decide_requirement(by_id["no-event"], quiet, [], 0, start=START, stop=STOP) is None
    assert decide_requirement(by_id["no-event"], quiet, [Event(0.7, "flag")], 0,
                              start=START, stop=STOP) == FINAL
    # inside every bound, before the windows end: nothing is decided
    for rid in ("always", "never", "tracks", "settles"):
        assert decide_requirement(by_id[rid], quiet, [], 0, start=START, stop=STOP) is None
