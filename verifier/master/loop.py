"""The fixed-step loop over a prepared plan: the hot path of the master.

For each macro step k (t_k = t0 + k h, computed, never accumulated):

1. routes marked "start" are applied (Jacobi: all of them; derived Gauss-Seidel: the cut
   inputs of stateful components; explicit order: inputs from components later in the
   order), so they carry the outputs at t_k;
2. each component in order: its values are copied into row k - k_first of its chunk arrays,
   the communication point k of the log and of the result (see below), then its "before" routes (outputs of components that already stepped,
   i.e. at t_k+1), ``fmi2SetReal/Integer/Boolean`` of its connected inputs,
   ``fmi2DoStep(t_k, h)``, ``fmi2GetReal/Integer/Boolean`` of its outputs (now at t_k+1).

Log alignment: every value logged at t_k is the value at t_k. A component's message for
point k is taken at the start of its turn in step k, before its "before" routes: its outputs
are then those at t_k (from its previous step) and each connected input holds the value
*belonging to* t_k - a start route input was just set to its source's output at t_k, a
"before" route input still holds what step k-1 set, the source's output after step k-1,
i.e. at t_k. So for every connection src -> dst the logged dst input equals the logged src
output at the same timestamp, under every scheme. (What the component consumes during step
k is its inputs at t_k+1 for "before" routes - that is the Gauss-Seidel scheme; the log
shows that value at t_k+1, where it belongs.)

So in step mode a component only ever sees set -> doStep -> get: no ``fmi2Get`` follows an
``fmi2Set`` without a ``fmi2DoStep`` in between. Status codes are checked after every call;
Discard, Error and Fatal stop the run (:class:`StepFailure`); Warning becomes an event.

This loop is the reference implementation; the compiled kernel (:mod:`verifier.master.kernel`)
makes the same calls in the same order and is what runs by default (``simulate(...,
kernel="python")`` selects this one).
"""

from __future__ import annotations

from .status import FmiStatus


class StepFailure(Exception):
    """An FMU call in the loop returned Discard/Error/Fatal at step ``k``; ``position`` is the
    index in the order of the component. Every call of a step comes after the component's
    point k was captured, so components up to ``position`` hold point k."""

    def __init__(self, k: int, position: int, component: str, function: str, status: int):
        self.k = k
        self.position = position
        self.component = component
        self.function = function
        self.status = FmiStatus(status)
        super().__init__(f"{component}: {function} returned {self.status.fmi_name}")


def run_steps(comps, k_first: int, k_end: int, t0: float, h: float, on_warning,
              stop_flag=None) -> int:
    """Run macro steps ``k_first .. k_end-1`` writing rows ``k - k_first`` of the components'
    chunk arrays; returns the index of the communication point reached (k_end, or k+1 when
    ``stop_flag`` - a (buffer, index) pair, the declared stop output - became true after
    step k). Raises :class:`StepFailure`."""
    # Flatten what the loop touches into tuples once: attribute lookups are the main cost
    # of a Python loop.
    rows = []
    for pos, c in enumerate(comps):
        r, i, b = c.real, c.integer, c.boolean
        inst = c.inst
        rows.append((
            pos, c.name, inst.component,
            c.before_routes, c.before_routes_tf,
            inst.f_setReal if r.n_in else None, r.vr_in, r.n_in, r.inp,
            inst.f_setInteger if i.n_in else None, i.vr_in, i.n_in, i.inp,
            inst.f_setBoolean if b.n_in else None, b.vr_in, b.n_in, b.inp,
            inst.f_getReal if r.n_out else None, r.vr_out, r.n_out, r.out,
            inst.f_getInteger if i.n_out else None, i.vr_out, i.n_out, i.out,
            inst.f_getBoolean if b.n_out else None, b.vr_out, b.n_out, b.out,
            inst.f_doStep, c.capturer(k_first),
        ))
    start_routes = [rt for c in comps for rt in c.start_routes]
    start_routes_tf = [rt for c in comps for rt in c.start_routes_tf]
    flag_buf, flag_idx = stop_flag if stop_flag else (None, 0)

    for k in range(k_first, k_end):
        t = t0 + k * h
        for d, di, s, si in start_routes:
            d[di] = s[si]
        for d, di, s, si, f, o in start_routes_tf:
            d[di] = s[si] * f + o
        for (pos, name, ptr, routes, routes_tf,
             set_r, vri_r, ni_r, in_r, set_i, vri_i, ni_i, in_i, set_b, vri_b, ni_b, in_b,
             get_r, vro_r, no_r, out_r, get_i, vro_i, no_i, out_i, get_b, vro_b, no_b, out_b,
             do_step, emit) in rows:
            emit(k)
            for d, di, s, si in routes:
                d[di] = s[si]
            for d, di, s, si, f, o in routes_tf:
                d[di] = s[si] * f + o
            if set_r is not None:
                st = set_r(ptr, vri_r, ni_r, in_r)
                if st:
                    _check(st, k, pos, name, "fmi2SetReal", on_warning, t)
            if set_i is not None:
                st = set_i(ptr, vri_i, ni_i, in_i)
                if st:
                    _check(st, k, pos, name, "fmi2SetInteger", on_warning, t)
            if set_b is not None:
                st = set_b(ptr, vri_b, ni_b, in_b)
                if st:
                    _check(st, k, pos, name, "fmi2SetBoolean", on_warning, t)
            st = do_step(ptr, t, h, 1)
            if st:
                _check(st, k, pos, name, "fmi2DoStep", on_warning, t)
            if get_r is not None:
                st = get_r(ptr, vro_r, no_r, out_r)
                if st:
                    _check(st, k, pos, name, "fmi2GetReal", on_warning, t + h)
            if get_i is not None:
                st = get_i(ptr, vro_i, no_i, out_i)
                if st:
                    _check(st, k, pos, name, "fmi2GetInteger", on_warning, t + h)
            if get_b is not None:
                st = get_b(ptr, vro_b, no_b, out_b)
                if st:
                    _check(st, k, pos, name, "fmi2GetBoolean", on_warning, t + h)
        if flag_buf is not None and flag_buf[flag_idx]:
            return k + 1
    return k_end


def complete_step(comps, k: int, position: int, t0: float, h: float, on_warning,
                  k_first: int) -> None:
    """Finish macro step ``k`` after the component at ``position`` ended the simulation in
    its ``fmi2DoStep`` (fmi2Discard with fmi2Terminated, having reached t_k+1): read its
    outputs, then give every component after it its turn of step k (point k into chunk row
    k - k_first, "before" routes, set, doStep, get), so that point k+1 is complete for all.
    Runs after either kernel returned. Start routes were
    applied when step k began. Raises :class:`StepFailure`."""
    t = t0 + k * h
    for pos, c in enumerate(comps[position:], start=position):
        inst, ptr = c.inst, c.inst.component
        if pos > position:
            c.capture(k - k_first)
            for d, di, s, si in c.before_routes:
                d[di] = s[si]
            for d, di, s, si, f, o in c.before_routes_tf:
                d[di] = s[si] * f + o
            for b, setf, what in ((c.real, inst.f_setReal, "fmi2SetReal"),
                                  (c.integer, inst.f_setInteger, "fmi2SetInteger"),
                                  (c.boolean, inst.f_setBoolean, "fmi2SetBoolean")):
                if b.n_in:
                    st = setf(ptr, b.vr_in, b.n_in, b.inp)
                    if st:
                        _check(st, k, pos, c.name, what, on_warning, t)
            st = inst.f_doStep(ptr, t, h, 1)
            if st:
                _check(st, k, pos, c.name, "fmi2DoStep", on_warning, t)
        for b, getf, what in ((c.real, inst.f_getReal, "fmi2GetReal"),
                              (c.integer, inst.f_getInteger, "fmi2GetInteger"),
                              (c.boolean, inst.f_getBoolean, "fmi2GetBoolean")):
            if b.n_out:
                st = getf(ptr, b.vr_out, b.n_out, b.out)
                if st:
                    _check(st, k, pos, c.name, what, on_warning, t + h)


def _check(status: int, k: int, pos: int, name: str, function: str, on_warning,
           t: float) -> None:
    if status == FmiStatus.WARNING:
        on_warning(name, function, t)
        return
    raise StepFailure(k, pos, name, function, status)
