"""One batch of the FMI call-sequence fuzz test, run as a child process (a crash of the FMU
ends this process, not the test session): ``python fmi_fuzz_driver.py FMU SEED N_SEQ N_CALLS``
prints one JSON line ``{"calls": n, "mismatches": [...]}``.

The oracle is the FMI 2.0 co-simulation state machine (FMI 2.0.x, section 4.2.4, the table of
functions allowed per state, which the FMU SDK's MASK_fmi2* definitions transcribe), written
here independently of the glue:

* a function called in a state where the standard allows it, with valid arguments, returns
  fmi2OK (the status functions may answer fmi2Discard: "not able to return the required
  status information");
* a function called where the standard does not allow it, or with invalid arguments, returns
  fmi2Error - the standard leaves the behaviour undefined; an FMU that checks must refuse;
* after fmi2Error the instance is in the state *error*, after fmi2Fatal in *fatal*;
  fmi2SetFMUstate restores the state machine of the FMU state it is given;
* in *error* the table allows the getters (for debugging), the FMU-state functions,
  fmi2SetDebugLogging, fmi2Reset and fmi2FreeInstance - not fmi2GetXXXStatus, which
  *terminated* allows (an FMU may implement error as a terminated instance, as the Reference
  FMUs do, but must then still refuse the status functions there);
* a value outside the min/max of the model description is refused with fmi2Error (the
  standard lets an FMU check it; ours do, at fmi2SetReal/fmi2SetInteger).
"""

from __future__ import annotations

import ctypes
import json
import math
import random
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from fmpy.fmi2 import fmi2FMUstate, fmi2ValueReference  # noqa: E402
from test_fmu_support import Instance  # noqa: E402

OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4
NAMES = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal"}

# states of the FMI 2.0 co-simulation state machine reachable without asynchronous steps
I, INIT, SC, SF, T, E, F = ("instantiated", "initializationMode", "stepComplete", "stepFailed",
                            "terminated", "error", "fatal")
# the standard's "allowed in" sets (stepInProgress and stepCanceled never occur here)
LIVE = {I, INIT, SC, SF, T, E}          # fmi2Reset, fmi2FreeInstance, the FMU-state functions
DEBUG = LIVE                             # fmi2SetDebugLogging
GET = {INIT, SC, SF, T, E}               # fmi2GetReal/Integer/Boolean
SET_FIXED = {I, INIT}                    # fmi2SetXXX of a fixed parameter
SET_TUNABLE = {I, INIT, SC}              # of a tunable parameter
SET_INPUT = {INIT, SC}                   # of an input (not generated in instantiated)
STATUS = {SC, SF, T}                     # fmi2GetXXXStatus
H = 1e-3


class Batch:
    def __init__(self, path: Path, rng: random.Random):
        self.path = path
        self.rng = rng
        self.calls = 0
        self.mismatches: list[dict] = []
        self.states: set[str] = set()

    # -- one sequence -----------------------------------------------------------------------
    def sequence(self, j: int, n_calls: int):
        self.inst = Instance(self.path, f"fuzz{j}")
        self.state, self.time = I, 0.0
        self.snapshots: list[tuple[fmi2FMUstate, str, float]] = []
        md_vars = list(self.inst.vars.values())
        self.reals = [v for v in md_vars if v.type == "Real"]
        self.ints = [v for v in md_vars if v.type == "Integer"]
        self.params = [v for v in md_vars if v.causality == "parameter"
                       and v.type in ("Real", "Integer") and v.start is not None]
        self.inputs = [v for v in md_vars if v.causality == "input" and v.type == "Real"
                       and v.start is not None]
        self.bad_vr = max(v.valueReference for v in md_vars) + 1000
        self.bounded = [v for v in self.params if v.min is not None or v.max is not None]
        ops = [o for o in dir(self) if o.startswith("op_")]
        self.seq, self.log = j, []
        for _ in range(n_calls):
            if self.state == F:
                break
            self.rng_op(ops)()
        self.inst.slave.freeInstance()

    def rng_op(self, ops):
        # mostly calls the standard allows here (to get deep into the machine), some not
        if self.rng.random() < 0.75:
            legal = [o for o in ops if self.state in getattr(self, o).allowed(self)]
            if legal:
                return getattr(self, self.rng.choice(legal))
        return getattr(self, self.rng.choice(ops))

    def check(self, name: str, allowed: set, status: int, ok=(OK,)):
        """Compare ``status`` with the oracle and move the state machine."""
        self.calls += 1
        self.states.add(self.state)
        expected = set(ok) if self.state in allowed else {ERROR}
        self.log.append(f"{name}@{self.state}->{NAMES.get(status, status)}")
        if status not in expected:
            self.mismatches.append({"sequence": self.seq, "call": name, "state": self.state,
                                    "got": NAMES.get(status, status),
                                    "expected": sorted(NAMES[s] for s in expected),
                                    "history": self.log[-6:]})
        if status == ERROR:
            self.state = E
        elif status == FATAL:
            self.state = F
        return status in (OK, WARNING, DISCARD) and self.state in allowed

    def call(self, fn: str, *args) -> int:
        return self.inst.status_of(fn, *args)

    # -- the operations: each declares the states the standard allows it in ----------------
    def _op(allowed):
        def deco(f):
            f.allowed = (lambda self: allowed) if not callable(allowed) else allowed
            return f
        return deco

    @_op({I})
    def op_setup_experiment(self):
        self.check("fmi2SetupExperiment", {I},
                   self.call("fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0))

    @_op({I})
    def op_enter_init(self):
        if self.check("fmi2EnterInitializationMode", {I},
                      self.call("fmi2EnterInitializationMode")):
            self.state = INIT

    @_op({INIT})
    def op_exit_init(self):
        if self.check("fmi2ExitInitializationMode", {INIT},
                      self.call("fmi2ExitInitializationMode")):
            self.state = SC

    @_op({SC})
    def op_do_step(self):
        status = self.call("fmi2DoStep", self.time, H, 1)
        was = self.state
        if self.check("fmi2DoStep", {SC}, status) and was == SC:
            self.time += H
        if was == SC and status == DISCARD:
            self.state = SF

    @_op({SC, SF})
    def op_terminate(self):
        if self.check("fmi2Terminate", {SC, SF}, self.call("fmi2Terminate")):
            self.state = T

    @_op(LIVE)
    def op_reset(self):
        if self.check("fmi2Reset", LIVE, self.call("fmi2Reset")):
            self.state, self.time = I, 0.0

    @_op(GET)
    def op_get_real(self):
        vars_ = self.rng.sample(self.reals, min(3, len(self.reals)))
        vr = (fmi2ValueReference * len(vars_))(*[v.valueReference for v in vars_])
        out = (ctypes.c_double * len(vars_))()
        self.check("fmi2GetReal", GET, self.call("fmi2GetReal", vr, len(vars_), out))

    @_op(GET)
    def op_get_integer(self):
        if not self.ints:
            return self.op_get_real()
        v = self.rng.choice(self.ints)
        vr = (fmi2ValueReference * 1)(v.valueReference)
        out = (ctypes.c_int * 1)()
        self.check("fmi2GetInteger", GET, self.call("fmi2GetInteger", vr, 1, out))

    @_op(set())
    def op_get_real_bad_vr(self):
        vr = (fmi2ValueReference * 1)(self.bad_vr)
        out = (ctypes.c_double * 1)()
        self.check("fmi2GetReal(bad vr)", set(), self.call("fmi2GetReal", vr, 1, out))

    @_op(lambda self: SET_FIXED | SET_TUNABLE)
    def op_set_parameter(self):
        v = self.rng.choice(self.params)
        allowed = SET_TUNABLE if v.variability == "tunable" else SET_FIXED
        vr = (fmi2ValueReference * 1)(v.valueReference)
        if v.type == "Real":
            status = self.call("fmi2SetReal", vr, 1, (ctypes.c_double * 1)(float(v.start)))
        else:
            status = self.call("fmi2SetInteger", vr, 1, (ctypes.c_int * 1)(int(v.start)))
        self.check(f"fmi2Set{v.type}({v.variability} parameter {v.name})", allowed, status)

    @_op(set())
    def op_set_out_of_range(self):
        # just outside a declared bound: refused in every state
        if not self.bounded:
            return self.op_get_real_bad_vr()
        v = self.rng.choice(self.bounded)
        side = self.rng.choice([s for s in ("min", "max") if getattr(v, s) is not None])
        bound = float(getattr(v, side))
        vr = (fmi2ValueReference * 1)(v.valueReference)
        if v.type == "Real":
            value = math.nextafter(bound, -math.inf if side == "min" else math.inf)
            status = self.call("fmi2SetReal", vr, 1, (ctypes.c_double * 1)(value))
        else:
            value = int(bound) + (-1 if side == "min" else 1)
            if not -2**31 <= value < 2**31:
                return self.op_get_real_bad_vr()
            status = self.call("fmi2SetInteger", vr, 1, (ctypes.c_int * 1)(value))
        self.check(f"fmi2Set{v.type}({v.name} = {value!r}, outside its {side})", set(), status)

    @_op(SET_INPUT)
    def op_set_input(self):
        if not self.inputs or self.state == I:
            return self.op_get_real()
        v = self.rng.choice(self.inputs)
        vr = (fmi2ValueReference * 1)(v.valueReference)
        self.check(f"fmi2SetReal(input {v.name})", SET_INPUT,
                   self.call("fmi2SetReal", vr, 1, (ctypes.c_double * 1)(float(v.start))))

    @_op(LIVE)
    def op_get_state(self):
        s = fmi2FMUstate()
        if self.check("fmi2GetFMUstate", LIVE, self.call("fmi2GetFMUstate", ctypes.byref(s))):
            self.snapshots.append((s, self.state, self.time))

    @_op(lambda self: LIVE if self.snapshots else set())
    def op_set_state(self):
        if not self.snapshots:
            return self.op_get_state()
        s, st, t = self.rng.choice(self.snapshots)
        if self.check("fmi2SetFMUstate", LIVE, self.call("fmi2SetFMUstate", s)):
            self.state, self.time = st, t

    @_op(lambda self: LIVE if self.snapshots else set())
    def op_free_state(self):
        if not self.snapshots:
            return self.op_get_state()
        k = self.rng.randrange(len(self.snapshots))
        s = self.snapshots[k][0]
        if self.check("fmi2FreeFMUstate", LIVE, self.call("fmi2FreeFMUstate", ctypes.byref(s))):
            self.snapshots.pop(k)

    @_op(lambda self: LIVE if self.snapshots else set())
    def op_serialize_roundtrip(self):
        if not self.snapshots:
            return self.op_get_state()
        s, st, t = self.rng.choice(self.snapshots)
        size = ctypes.c_size_t()
        if not self.check("fmi2SerializedFMUstateSize", LIVE,
                          self.call("fmi2SerializedFMUstateSize", s, ctypes.byref(size))):
            return
        buf = (ctypes.c_char * size.value)()
        if not self.check("fmi2SerializeFMUstate", LIVE,
                          self.call("fmi2SerializeFMUstate", s, buf, size.value)):
            return
        new = fmi2FMUstate()
        if self.check("fmi2DeSerializeFMUstate", LIVE,
                      self.call("fmi2DeSerializeFMUstate", buf, size.value,
                                ctypes.byref(new))):
            self.snapshots.append((new, st, t))

    @_op(DEBUG)
    def op_debug_logging(self):
        self.check("fmi2SetDebugLogging", DEBUG, self.call("fmi2SetDebugLogging", 0, 0, None))

    @_op(STATUS)
    def op_terminated_status(self):
        out = ctypes.c_int()
        self.check("fmi2GetBooleanStatus(fmi2Terminated)", STATUS,
                   self.call("fmi2GetBooleanStatus", 3, ctypes.byref(out)), ok=(OK, DISCARD))

    @_op(STATUS)
    def op_last_successful_time(self):
        out = ctypes.c_double()
        self.check("fmi2GetRealStatus(fmi2LastSuccessfulTime)", STATUS,
                   self.call("fmi2GetRealStatus", 2, ctypes.byref(out)), ok=(OK, DISCARD))

    @_op(set())
    def op_cancel_step(self):
        # allowed only in stepInProgress, which a synchronous FMU never enters
        self.check("fmi2CancelStep", set(), self.call("fmi2CancelStep"))

    del _op


def main(argv):
    path, seed, n_seq, n_calls = Path(argv[1]), int(argv[2]), int(argv[3]), int(argv[4])
    batch = Batch(path, random.Random(seed))
    for j in range(n_seq):
        batch.sequence(j, n_calls)
    print(json.dumps({"calls": batch.calls, "mismatches": batch.mismatches,
                      "states": sorted(batch.states)}))


if __name__ == "__main__":
    main(sys.argv)
