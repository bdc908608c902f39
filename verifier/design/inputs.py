"""Design inputs: every choice of section V and VI is a parameter with the paper's default.

Changing the requirements and quickly getting the controller (section II, Fig 20) is one call:
``design_controller(vehicle, DesignInputs(x_max=(...), period=2e-3))``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from ..errors import InputError
from ..names import did_you_mean
from ..units import UnitParseError, parse_quantity

RPM = 2 * math.pi / 60


@dataclass(frozen=True)
class DesignInputs:
    """Inputs of the LQG design, SI units (floats in the units below); with units, use
    :meth:`from_quantities` or :func:`verifier.controller_design`.

    x_max
        Bryson's maximum state errors [m, rad, m/s, rad/s] (section V-B: 0.01 m, 20 deg,
        0.0151 m/s, 1 rpm).
    u_max
        Bryson's maximum input [N m]. The paper takes 2 x 90 % x 8.5e-3 "kg m" = 0.0153 and uses
        that number as is, although 8.5e-3 kgf m is 0.0834 N m per motor; the default keeps the
        paper's 0.0153 so that K of eq 49 is reproduced.
    alpha, beta
        Bryson weights; sum(alpha^2) = 1 and sum(beta^2) = 1 (eq 48). ``None`` = equal weights.
    placement_pole
        Where pole placement (eq 43) moves the unstable open-loop pole [1/s].
    period
        Sample period of the discrete controller [s].
    process_noise
        Diagonal of the continuous process-noise intensity R_v of eq 56, per state
        [m^2/s, rad^2/s, m^2/s^3, rad^2/s^3]. The paper's eq 62 gives R_v = 0.1 R_w, which has the
        wrong shape (R_w is 3x3, R_v 4x4). The default puts most of the process noise on the
        velocities (unmeasured torque disturbances such as a push) and 1e-4 rad^2/s on the tilt:
        with 1e-10 there (first iteration of the Fig 20 loop) the tilt estimate started at 0 and
        took ~14 s to reach the accelerometer's reading, and a 30 deg initial tilt was lost; with
        1e-4 the estimator converges in a fraction of a second and tilts up to about 33 deg and
        0.1 s pushes up to about 5 N are recovered on the nonlinear plant with sensor noise.
    accel_motion_std
        Extra standard deviation of the accelerometer tilt [rad] that accounts for the chassis'
        own linear acceleration, which atan2(-a_x, a_z) cannot tell from gravity (section IV-C).
    """

    x_max: tuple[float, float, float, float] = (0.01, math.radians(20.0), 0.0151, 1.0 * RPM)
    u_max: float = 0.0153
    alpha: tuple[float, ...] | None = None
    beta: tuple[float, ...] | None = None
    placement_pole: float = -80.0
    period: float = 1e-3
    process_noise: tuple[float, float, float, float] = (1e-10, 1e-4, 1e-2, 1e0)
    accel_motion_std: float = math.radians(2.0)

    def with_values(self, **changes) -> "DesignInputs":
        """A copy with fields replaced by SI floats (``period=2e-3``)."""
        return replace(self, **changes)

    @classmethod
    def from_quantities(cls, **inputs) -> "DesignInputs":
        """DesignInputs from quantities with units, as a requirement file's ``design:``
        block writes them: ``DesignInputs.from_quantities(period="2 ms", x_max=["2 cm",
        "20 deg", "1.51 cm/s", "1 rpm"])``; a bare number is refused for a dimensional
        input. Unset inputs keep the defaults."""
        return design_inputs_from_mapping(inputs, base=cls())


# file key -> (field, unit(s)); used by requirement files and the CLI to override inputs
_KEYS = {
    "x_max": ("x_max", ("m", "rad", "m/s", "rad/s")),
    "u_max": ("u_max", "N*m"),
    "placement_pole": ("placement_pole", "1/s"),
    "period": ("period", "s"),
    "process_noise": ("process_noise", ("m^2/s", "rad^2/s", "m^2/s^3", "rad^2/s^3")),
    "accel_motion_std": ("accel_motion_std", "rad"),
}


def design_inputs_from_mapping(data: dict, *, base: DesignInputs | None = None, node=None,
                               path: str = "design") -> DesignInputs:
    """Parse ``{"period": "2 ms", "x_max": ["1 cm", "20 deg", ...]}`` into DesignInputs.

    ``node`` (a :class:`verifier.yamlfile.Node`) lets errors name the file and line.
    """
    def err(sub: str, msg: str):
        if node is not None:
            return node.error(sub, msg)
        return InputError(msg, field=sub)

    base = base or DesignInputs()
    changes = {}
    if not isinstance(data, dict):
        raise err(path, "expected a mapping of design inputs")
    for key, raw in data.items():
        sub = f"{path}.{key}"
        if key not in _KEYS:
            raise err(sub, f"unknown design input '{key}'{did_you_mean(key, _KEYS)}; "
                           f"known: {', '.join(_KEYS)}")
        fname, unit = _KEYS[key]
        try:
            if isinstance(unit, tuple):
                if not isinstance(raw, list) or len(raw) != len(unit):
                    raise err(sub, f"expected a list of {len(unit)} quantities in {', '.join(unit)}")
                value = tuple(parse_quantity(r, u) for r, u in zip(raw, unit))
                if any(x <= 0 for x in value):
                    raise err(sub, "every entry must be positive")
            else:
                value = parse_quantity(raw, unit)
                if fname in ("u_max", "period", "accel_motion_std") and not value > 0:
                    raise err(sub, f"must be positive, got {raw!r}")
                if fname == "placement_pole" and not value < 0:
                    raise err(sub, f"must be negative (a stable pole), got {raw!r}")
        except UnitParseError as exc:
            raise err(sub, str(exc)) from None
        changes[fname] = value
    return replace(base, **changes)


def design_input_names() -> list[str]:
    """Names of the fields of :class:`DesignInputs`, in order."""
    return [f.name for f in fields(DesignInputs)]
