"""``verify design``: the LTI analysis and the controller design, as text or JSON."""

from __future__ import annotations

import json

import numpy as np

from ..design import DesignInputs, design_controller
from .options import positive_quantity
from ..vehicle import load_vehicle


def add_arguments(parser) -> None:
    parser.add_argument("--vehicle", metavar="FILE", help="vehicle parameter file (YAML with units); "
                        "default: the nominal vehicle of the paper")
    parser.add_argument("--period", default="1 ms", help="controller sample period, with unit "
                        "(default: 1 ms)")
    parser.add_argument("--format", choices=("text", "json"), default="text")


def run(args) -> int:
    vehicle = load_vehicle(args.vehicle)
    period = positive_quantity(args.period, "s", "--period")
    design = design_controller(vehicle, DesignInputs(period=period))
    if args.format == "json":
        print(json.dumps(design.to_dict(), indent=1))
    else:
        print(format_text(design))
    return 0


def _vec(a, fmt="{:.4f}") -> str:
    return "[" + " ".join(fmt.format(x) for x in np.ravel(a)) + "]"


def _poles(p) -> str:
    p = np.asarray(p, dtype=complex)
    p = p[np.lexsort((p.imag, p.real))]
    return ", ".join(f"{z.real:.4f}" if abs(z.imag) < 1e-9 else f"{z.real:.4f}{z.imag:+.4f}j"
                     for z in p)


def _mat(a, fmt="{:11.4g}") -> str:
    return "\n".join("    " + " ".join(fmt.format(x) for x in row) for row in np.atleast_2d(a))


def format_text(d) -> str:
    num = " ".join(f"{c:+.4g}" for c in d.tf_num)
    den = " ".join(f"{c:+.4g}" for c in d.tf_den)
    lines = [
        f"vehicle: {d.vehicle.source}",
        "LTI model (eq 28), state [x_t m, theta rad, x_t_dot m/s, theta_dot rad/s], input T_w N m",
        "  A =", _mat(d.A), "  B1 =", _mat(d.B[:, :1].T),
        f"  open-loop poles: {_poles(d.open_loop_poles)}",
        f"  T_w -> x_t (eq 29): num {num} / den {den}  (highest power first)",
        f"  controllability rank (eq 41): {d.controllable_rank}   observability rank (eq 51): "
        f"{d.observable_rank}   without x_t: {d.observable_rank_without_x}",
        "LQR by Bryson's rule (eqs 44-49)",
        f"  Q = diag{_vec(np.diag(d.Q), '{:.4g}')}   R = {d.R[0, 0]:.5g}",
        f"  K = {_vec(d.K_lqr)}",
        f"  closed-loop poles: {_poles(d.lqr_poles)}",
        f"Pole placement (eq 43), unstable pole -> {d.inputs.placement_pole:g}",
        f"  K = {_vec(d.K_place)}",
        "Kalman filter, continuous (eqs 56-61), y = [x_enc m, theta_acc rad, theta_dot rad/s]",
        "  C =", _mat(d.C), "  L =", _mat(d.L),
        f"  poles: {_poles(d.kalman_poles)}",
        f"Discrete LQG at {d.period * 1e3:g} ms (ZOH)",
        f"  K = {_vec(d.K)}",
        "  M (measurement update) =", _mat(d.M),
        f"  |closed-loop eigenvalues| max {np.max(np.abs(d.discrete_poles)):.6f}: "
        f"{'stable' if d.discrete_stable else 'UNSTABLE'}",
    ]
    return "\n".join(lines)
