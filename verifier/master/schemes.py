"""The master's schemes: one :class:`Scheme` per co-simulation algorithm, in one registry.

A scheme says how the components are ordered in a macro step (and which connections are
cut) and, for each connection, whether its value is routed when the step starts (the
source's output at t_k) or just before its destination steps (the newest value). The loop
itself is the same for every scheme (:mod:`verifier.master.loop`); adding a scheme means one
:class:`Scheme` here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ..errors import InputError
from ..names import did_you_mean
from .graph import check_order, gauss_seidel_order

#: (order, cut) of a scheme: the components in stepping order, and the set of (source,
#: destination) connections routed at the start of the step whatever the order (None: none)
Order = tuple[list[str], "set[tuple[str, str]] | None"]


@dataclass(frozen=True)
class Scheme:
    """One master algorithm.

    ``derive(components, edges, stateful)`` gives the (order, cut) from the connection graph
    (``edges``: (source, destination) component pairs; ``stateful``: the components with
    continuous states); ``explicit_order``: whether a given order may replace it;
    ``all_at_start``: every connection is routed when the step starts (Jacobi).
    """

    name: str
    title: str
    description: str
    derive: Callable[[list[str], list[tuple[str, str]], list[str]], Order]
    explicit_order: bool = False
    all_at_start: bool = False
    aliases: tuple[str, ...] = ()

    def order(self, components: list[str], edges, stateful, explicit=None) -> Order:
        """(order, cut) of this scheme; ``explicit``: a given order (list of component names
        or ``"a,b,c"``), for a scheme that takes one."""
        if explicit is None:
            return self.derive(components, list(edges), list(stateful))
        if not self.explicit_order:
            raise InputError(f"an explicit order applies to the "
                             f"{', '.join(s.title for s in SCHEMES.values() if s.explicit_order)}"
                             " scheme only", field="order")
        return check_order(explicit.split(",") if isinstance(explicit, str) else explicit,
                           components), None

    def at_start(self, later: bool, cut_edge: bool) -> bool:
        """Whether a connection is routed when the step starts: ``later`` - its source comes
        at or after its destination in the order (it has not stepped yet, so its value is
        the one at t_k either way); ``cut_edge`` - the connection is cut by the order."""
        return self.all_at_start or later or cut_edge


def _jacobi(components, edges, stateful) -> Order:
    return list(components), None


GAUSS_SEIDEL = Scheme(
    "gauss-seidel", "Gauss-Seidel", "each component reads the newest outputs of the components before it "
    "(order derived from the connection graph, see verifier.master.graph)",
    gauss_seidel_order, explicit_order=True, aliases=("gs", "gaussseidel"))
JACOBI = Scheme("jacobi", "Jacobi", "every component reads the outputs at the start of the step",
                _jacobi, all_at_start=True, aliases=("j",))

#: scheme name -> :class:`Scheme`; the first is the default
SCHEMES: dict[str, Scheme] = {s.name: s for s in (GAUSS_SEIDEL, JACOBI)}
DEFAULT_SCHEME = next(iter(SCHEMES))


def scheme_named(text, error=None) -> Scheme:
    """The scheme of a user spelling (``gauss-seidel``, ``Gauss_Seidel``, ``gs``, ``j``...);
    ``error(msg)`` builds the exception for an unknown one (default: InputError on the
    ``scheme`` field)."""
    key = str(text).strip().lower().replace("_", "-").replace(" ", "-")
    for s in SCHEMES.values():
        if key == s.name or key in s.aliases:
            return s
    msg = (f"unknown scheme '{text}' (one of {', '.join(SCHEMES)})"
           f"{did_you_mean(str(text), SCHEMES)}")
    raise error(msg) if error else InputError(msg, field="scheme")
