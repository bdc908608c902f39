"""Orders from the connection graph: the Gauss-Seidel order of the components and the order
in which initialization mode resolves direct feedthrough. Pure functions, no FMUs.

Gauss-Seidel rule (derived order)
---------------------------------
Every connection into a component that declares continuous states (``ModelStructure/
Derivatives`` non-empty) is *cut*: such a component integrates its inputs over the step, so
it takes them held from the start of the step, t_k (a zero-order hold, exactly what a
sampled-data controller's output is). Those components step first, in SSD order, and their
cut inputs are routed at the start of the macro step. The remaining graph must be acyclic; it
is ordered topologically (ties in SSD order) and each of its components reads the newest
outputs, at t_k+1, of the components before it. For the closed loop this gives
``plant, scenario, sensors, controller``: the sensors sample the plant state at t_k+1 and the
controller's command for [t_k+1, t_k+2) uses that sample - no added latency, the ideal
sampled-data loop. A cycle without a stateful component is an error that names it and asks
for an explicit order.

An explicit ``order`` overrides this: then every input is routed just before its component
steps (classic Gauss-Seidel: each reads the newest value available - at t_k+1 from a
component earlier in the order, at t_k from one later in the order, which has not stepped).

Log rule
--------
The log (and ``RunResult``) labels every value with the time it belongs to: a component's
outputs at t_k and each of its connected inputs with the value belonging to t_k, i.e. its
source's output at t_k. So the consumer of a newest-value connection, which reads its
source's output at t_k+1 during macro step k, shows that value at t_k+1, not at t_k. The
invariant: for every connection src -> dst, the logged dst input equals the logged src
output at the same timestamp, under every scheme (Jacobi trivially: there every input is
set from the outputs at t_k as the step starts). How the loop achieves it is described in
:mod:`verifier.master.loop`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from ..errors import InputError
from ..names import did_you_mean


def find_cycle(nodes: Iterable[str], deps: Mapping[str, Iterable[str]]) -> list[str] | None:
    """One cycle ``[a, b, ..., a]`` in the graph where ``deps[n]`` are the nodes n needs
    first (edges dep -> n), or None."""
    nodes = list(nodes)
    color = {n: 0 for n in nodes}  # 0 new, 1 on stack, 2 done
    parent: dict[str, str] = {}
    for root in nodes:
        if color[root]:
            continue
        stack = [(root, iter(sorted(deps.get(root, ()))))]
        color[root] = 1
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                color[node] = 2
                stack.pop()
                continue
            if nxt not in color:
                continue
            if color[nxt] == 1:
                # nxt is on the stack: walk the parents from node back up to nxt
                path = [nxt]
                cur = node
                while cur != nxt:
                    path.append(cur)
                    cur = parent[cur]
                path.append(nxt)
                # nxt feeds node, node feeds parent[node], ... back to nxt: data-flow order
                return path
            if color[nxt] == 0:
                color[nxt] = 1
                parent[nxt] = node
                stack.append((nxt, iter(sorted(deps.get(nxt, ())))))
    return None


def topological_order(nodes: list[str], deps: Mapping[str, Iterable[str]]) -> list[str] | None:
    """Kahn's algorithm; ties keep the order of ``nodes``. None if there is a cycle."""
    index = {n: i for i, n in enumerate(nodes)}
    remaining = {n: {d for d in deps.get(n, ()) if d in index and d != n} for n in nodes}
    if any(n in deps.get(n, ()) for n in nodes):
        return None
    users: dict[str, list[str]] = {n: [] for n in nodes}
    for n, ds in remaining.items():
        for d in ds:
            users[d].append(n)
    ready = sorted((n for n in nodes if not remaining[n]), key=index.get)
    out = []
    while ready:
        n = ready.pop(0)
        out.append(n)
        for u in users[n]:
            remaining[u].discard(n)
            if not remaining[u]:
                ready.append(u)
        ready.sort(key=index.get)
    return out if len(out) == len(nodes) else None


def gauss_seidel_order(components: list[str], edges: Iterable[tuple[str, str]],
                       stateful: Iterable[str]) -> tuple[list[str], set[tuple[str, str]]]:
    """Derived Gauss-Seidel order (see the module docstring) and the set of cut edges
    ``(source, destination)`` whose values are taken at t_k."""
    stateful = [c for c in components if c in set(stateful)]
    edges = [(s, d) for s, d in edges if s != d or d not in stateful]
    cut = {(s, d) for s, d in edges if d in stateful}
    rest = [c for c in components if c not in stateful]
    deps: dict[str, set[str]] = {c: set() for c in rest}
    for s, d in edges:
        if (s, d) in cut or d not in deps:
            continue
        if s in deps:
            deps[d].add(s)
    order = topological_order(rest, deps)
    if order is None:
        cycle = find_cycle(rest, deps) or rest
        raise InputError(
            "the connections form a feedback loop through components without continuous "
            f"states ({' -> '.join(cycle)}): no Gauss-Seidel order can be derived; give one "
            "explicitly (--order a,b,c) or use the Jacobi scheme", field="order")
    return stateful + order, cut


def check_order(order: Iterable[str], components: list[str]) -> list[str]:
    """Validate a user-given Gauss-Seidel order: a permutation of ``components``."""
    order = [c.strip() for c in order]
    for c in order:
        if c not in components:
            raise InputError(f"unknown component '{c}' in the order"
                             f"{did_you_mean(c, components)} (components: "
                             f"{', '.join(components)})", field="order")
    dup = {c for c in order if order.count(c) > 1}
    if dup:
        raise InputError(f"component(s) {', '.join(sorted(dup))} appear twice in the order",
                         field="order")
    missing = [c for c in components if c not in order]
    if missing:
        raise InputError(f"the order misses {', '.join(missing)}", field="order")
    return order


def initialization_order(nodes: list[str], deps: Mapping[str, Iterable[str]]) -> list[str]:
    """Order of the variables ``component.variable`` in initialization mode: each after the
    ones it depends on (an input after its source output, an output after the inputs its
    ``InitialUnknowns`` entry lists). A cycle is an algebraic loop: InputError listing it."""
    order = topological_order(nodes, deps)
    if order is None:
        cycle = find_cycle(nodes, deps) or nodes
        raise InputError("algebraic loop in initialization: " + " -> ".join(cycle)
                         + " (every variable in the cycle depends directly on the previous "
                         "one; break it with a component that has no direct feedthrough)",
                         field="connections")
    return order
