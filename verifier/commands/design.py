"""``verify design``: the LTI analysis and the controller design, as text or JSON."""

from __future__ import annotations

import json

import numpy as np

from ..design import DesignError, DesignInputs, design_controller
from .options import positive_quantity
from ..vehicle import load_vehicle


#: option -> (design input key of verifier.design.inputs, help); units as in a
#: requirement file's design: block, every value with its unit
DESIGN_OPTIONS = {
    "--x-max": ("x_max", "Bryson's maximum state errors of x_t, theta, x_t_dot, theta_dot, "
                "comma-separated (default: '1 cm, 20 deg, 1.51 cm/s, 1 rpm', section V-B)"),
    "--u-max": ("u_max", "Bryson's maximum wheel torque (default: 0.0153 N*m, as the paper)"),
    "--placement-pole": ("placement_pole", "where pole placement (eq 43) moves the unstable "
                         "pole (default: -80 1/s)"),
    "--R-v": ("process_noise", "process-noise intensities of x_t, theta, x_t_dot, theta_dot, "
              "comma-separated (default: '1e-10 m^2/s, 1e-4 rad^2/s, 1e-2 m^2/s^3, "
              "1 rad^2/s^3')"),
    "--accel-motion-std": ("accel_motion_std", "extra standard deviation of the accelerometer "
                           "tilt from the chassis' own acceleration (default: 2 deg)"),
}


def add_arguments(parser) -> None:
    """Adds the options of ``verify design`` to ``parser`` (quantities with their units)."""
    parser.add_argument("--vehicle", metavar="FILE", help="vehicle parameter file (YAML with units); "
                        "default: the nominal vehicle of the paper")
    parser.add_argument("--period", default="1 ms", help="controller sample period, with unit "
                        "(default: 1 ms)")
    for option, (key, text) in DESIGN_OPTIONS.items():
        aliases = ("--process-noise",) if key == "process_noise" else ()
        parser.add_argument(option, *aliases, dest=key, metavar="Q", help=text)
    parser.add_argument("--format", choices=("text", "json"), default="text")


def design_inputs_from_options(args) -> DesignInputs:
    """DesignInputs from the command line; errors name the option."""
    from ..design.inputs import design_inputs_from_mapping
    from ..errors import InputError

    period = positive_quantity(args.period, "s", "--period")
    given, option_of = {}, {}
    for option, (key, _) in DESIGN_OPTIONS.items():
        raw = getattr(args, key, None)
        if raw is None:
            continue
        option_of[key] = option
        given[key] = [x.strip() for x in raw.split(",")] if key in ("x_max", "process_noise") \
            else raw
    try:
        return design_inputs_from_mapping(given, base=DesignInputs(period=period), path="design")
    except InputError as exc:
        key = (exc.field or "").partition(".")[2]
        exc.field = option_of.get(key, exc.field)
        raise


def run(args) -> int:
    """Prints the LQG design for the vehicle and options of ``args`` (text or JSON); returns the
    exit status."""
    vehicle = load_vehicle(args.vehicle)
    try:
        design = design_controller(vehicle, design_inputs_from_options(args))
    except DesignError as exc:
        # name the option that made the design unsolvable: a non-default period first
        exc.field = "--period" if args.period != "1 ms" else ("--vehicle" if args.vehicle
                                                                else None)
        raise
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
    """The design ``d`` as text: LTI model, LQR, pole placement, Kalman filter and discrete LQG
    (state in m, rad, m/s, rad/s; torque in N m; the period printed in ms)."""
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
