"""Vehicle parameters (Table I and section IV of the paper) loaded from a YAML file with units.

The file is strict: every key must be known, every number must carry a unit of the right
dimension, and physical bounds are checked. Errors name ``file:line`` and the dotted key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from functools import lru_cache
from importlib import resources
from pathlib import Path

from .errors import InputError
from .names import did_you_mean
from .units import UnitParseError, parse_quantity
from .yamlfile import Node, load_yaml, load_yaml_text

DEFAULT_VEHICLE = "vehicle.yaml"


@dataclass(frozen=True)
class Vehicle:
    """All vehicle parameters in SI units (m, kg, s, rad, N)."""

    m_b: float          #: chassis mass [kg]
    I_b: float          #: chassis inertia about the wheel axis [kg m^2]
    l: float            #: axle to chassis centre of mass [m]
    ground_angle: float  #: tilt at which the chassis hits the ground [rad]
    r_w: float          #: wheel radius [m]
    m_w: float          #: mass of one wheel [kg]
    I_w: float          #: inertia of one wheel [kg m^2]
    b_w: float          #: wheel-ground damping per wheel [N m s/rad]
    g: float            #: gravity [m/s^2]
    n_motors: int       #: number of driven wheels / motors
    gear_ratio: float   #: motor revolutions per wheel revolution
    tau_m: float        #: torque modulator time constant [s]
    torque_max_motor: float  #: maximum torque of one motor after the gearbox [N m]
    wheel_speed_max: float   #: wheel speed limit [rad/s]
    encoder_pulses: int     #: encoder pulses per motor revolution
    encoder_edges: int      #: counted edges per pulse
    imu_distance: float     #: IMU distance from the axle along the chassis axis [m]
    gyro_full_scale: float  #: [rad/s]
    gyro_sensitivity: float  #: [LSB per rad/s]
    gyro_noise_density: float  #: [rad/s/sqrt(Hz)]
    gyro_natural_frequency: float  #: mechanical mode [Hz]
    gyro_damping: float     #: [-]
    gyro_bias: float        #: [rad/s]
    accel_full_scale: float  #: [m/s^2]
    accel_sensitivity: float  #: [LSB per m/s^2]
    accel_noise_density: float  #: [m/s^2/sqrt(Hz)]
    accel_sample_rate: float  #: [Hz]
    accel_bias: float       #: [m/s^2]
    source: str = "<builtin>"  #: file the values came from
    hifi: "HiFi | None" = None  #: parameters of the high-fidelity plant (``hifi:`` section)

    # Derived quantities of eq 14 -------------------------------------------------------
    @property
    def m_eq(self) -> float:
        """m_eq = m_b + 2 m_w + 2 I_w / r_w^2 (eq 14), for two wheels."""
        return self.m_b + self.n_motors * (self.m_w + self.I_w / self.r_w ** 2)

    @property
    def I_eq(self) -> float:
        """I_eq = I_b + m_b l^2 (eq 14)."""
        return self.I_b + self.m_b * self.l ** 2

    @property
    def torque_max(self) -> float:
        """Total wheel torque limit T_w,max = n_motors x per-motor limit [N m]."""
        return self.n_motors * self.torque_max_motor

    @property
    def encoder_resolution(self) -> float:
        """Delta of eq 30: motor-shaft angle per count [rad]."""
        return 2 * math.pi / (self.encoder_pulses * self.encoder_edges)

    def with_values(self, **changes) -> "Vehicle":
        """A copy with the fields of ``changes`` replaced (values in SI units)."""
        return replace(self, **changes)


@dataclass(frozen=True)
class HiFi:
    """Parameters of the high-fidelity validation plant PlantHiFi (docs/hifi_plant.md), SI."""

    track_width: float            #: distance of the two wheel contact points [m]
    I_roll: float                 #: chassis inertia about the forward axis through the COM [kg m^2]
    I_yaw: float                  #: chassis inertia about its own axis through the COM [kg m^2]
    I_wd: float                   #: wheel inertia about a diameter [kg m^2]
    mu_static: float              #: static friction coefficient [-]
    mu_dynamic: float             #: dynamic friction coefficient [-]
    v_stribeck: float             #: Stribeck velocity [m/s]
    v_reg: float                  #: slip regularisation velocity [m/s]
    supply_voltage: float         #: H-bridge supply [V]
    k_e: float                    #: back-EMF constant = torque constant at the motor shaft [V s/rad]
    resistance: float             #: winding resistance [ohm]
    inductance: float             #: winding inductance [H]
    current_limit: float          #: H-bridge current limit [A]
    rotor_inertia: float          #: rotor inertia at the motor shaft [kg m^2]
    gear_coulomb: float           #: gearbox Coulomb friction at the output [N m]
    gear_friction_velocity: float  #: regularisation speed of the Coulomb friction [rad/s]
    backlash: float               #: total play at the gearbox output [rad]
    gear_stiffness: float         #: mesh stiffness at the output [N m/rad]
    gear_damping: float           #: mesh damping at the output [N m s/rad]
    motor_spread: float           #: relative k_t/k_e spread between the motors [-]
    ground_stiffness: float       #: vertical stiffness of one wheel-ground contact [N/m]
    ground_damping: float         #: vertical damping of one wheel-ground contact [N s/m]


#: key in the ``hifi:`` section -> (field, unit, bound)
_HIFI_SCHEMA: dict[str, tuple[str, str, str]] = {
    "track_width": ("track_width", "m", ">0"),
    "chassis_roll_inertia": ("I_roll", "kg*m^2", ">=0"),
    "chassis_yaw_inertia": ("I_yaw", "kg*m^2", ">=0"),
    "wheel_diametral_inertia": ("I_wd", "kg*m^2", ">=0"),
    "mu_static": ("mu_static", "", ">0"),
    "mu_dynamic": ("mu_dynamic", "", ">0"),
    "stribeck_velocity": ("v_stribeck", "m/s", ">0"),
    "slip_regularisation": ("v_reg", "m/s", ">0"),
    "supply_voltage": ("supply_voltage", "V", ">0"),
    "back_emf_constant": ("k_e", "V*s/rad", ">0"),
    "winding_resistance": ("resistance", "ohm", ">0"),
    "winding_inductance": ("inductance", "H", ">=0"),
    "current_limit": ("current_limit", "A", ">0"),
    "rotor_inertia": ("rotor_inertia", "kg*m^2", ">=0"),
    "gear_coulomb_friction": ("gear_coulomb", "N*m", ">=0"),
    "gear_friction_velocity": ("gear_friction_velocity", "rad/s", ">0"),
    "backlash": ("backlash", "rad", ">=0"),
    "gear_stiffness": ("gear_stiffness", "N*m/rad", ">0"),
    "gear_damping": ("gear_damping", "N*m*s/rad", ">=0"),
    "motor_spread": ("motor_spread", "", ">=0"),
    "ground_stiffness": ("ground_stiffness", "N/m", ">0"),
    "ground_damping": ("ground_damping", "N*s/m", ">=0"),
}


def _hifi_from_node(node: Node, entries) -> HiFi:
    if not isinstance(entries, dict):
        raise node.error("hifi", "expected a mapping of parameters")
    values = {}
    for key, raw in entries.items():
        spec = _HIFI_SCHEMA.get(key)
        if spec is None:
            raise node.error(f"hifi.{key}", f"unknown key '{key}'{did_you_mean(key, _HIFI_SCHEMA)}")
        fname, unit, bound = spec
        values[fname] = _convert(node, f"hifi.{key}", raw, unit, bound)
    missing = [f"hifi.{k}" for k in _HIFI_SCHEMA if _HIFI_SCHEMA[k][0] not in values]
    if missing:
        raise node.error("hifi", f"missing key(s): {', '.join(missing)}")
    if values["mu_dynamic"] > values["mu_static"]:
        raise node.error("hifi.mu_dynamic", "must not exceed mu_static")
    if values["motor_spread"] >= 1:
        raise node.error("hifi.motor_spread", "must be below 1 (a relative spread)")
    return HiFi(**values)


# key in file -> (field, unit, lower bound or None, strictly positive?)
_SCHEMA: dict[str, dict[str, tuple[str, str, str]]] = {
    "chassis": {
        "mass": ("m_b", "kg", ">0"),
        "inertia": ("I_b", "kg*m^2", ">0"),
        "com_distance": ("l", "m", ">0"),
        "ground_angle": ("ground_angle", "rad", ">0"),
    },
    "wheel": {
        "radius": ("r_w", "m", ">0"),
        "mass": ("m_w", "kg", ">=0"),
        "inertia": ("I_w", "kg*m^2", ">=0"),
        "ground_damping": ("b_w", "N*m*s/rad", ">=0"),
    },
    "environment": {"gravity": ("g", "m/s^2", ">0")},
    "actuator": {
        "motors": ("n_motors", "int", ">0"),
        "gear_ratio": ("gear_ratio", "", ">0"),
        "time_constant": ("tau_m", "s", ">=0"),
        "max_torque_per_motor": ("torque_max_motor", "N*m", ">0"),
        "max_wheel_speed": ("wheel_speed_max", "rad/s", ">0"),
    },
    "encoder": {
        "pulses_per_rev": ("encoder_pulses", "int", ">0"),
        "edges_per_pulse": ("encoder_edges", "int", ">0"),
    },
    "imu": {"distance_from_axle": ("imu_distance", "m", "any")},
    "gyro": {
        "full_scale": ("gyro_full_scale", "rad/s", ">0"),
        "sensitivity": ("gyro_sensitivity", "s/rad", ">0"),
        "noise_density": ("gyro_noise_density", "rad/s/Hz^0.5", ">=0"),
        "natural_frequency": ("gyro_natural_frequency", "Hz", ">0"),
        "damping_ratio": ("gyro_damping", "", ">0"),
        "bias": ("gyro_bias", "rad/s", "any"),
    },
    "accelerometer": {
        "full_scale": ("accel_full_scale", "m/s^2", ">0"),
        "sensitivity": ("accel_sensitivity", "s^2/m", ">0"),
        "noise_density": ("accel_noise_density", "m/s^2/Hz^0.5", ">=0"),
        "sample_rate": ("accel_sample_rate", "Hz", ">0"),
        "bias": ("accel_bias", "m/s^2", "any"),
    },
}


def vehicle_from_node(node: Node) -> Vehicle:
    """Build a :class:`Vehicle` from a loaded YAML document, checking every key."""
    doc = node.value
    if not isinstance(doc, dict):
        raise node.error("", "a vehicle file is a mapping of sections "
                             f"({', '.join(_SCHEMA)})")
    values: dict[str, float] = {}
    hifi = None
    for section, entries in doc.items():
        if section == "hifi":
            hifi = _hifi_from_node(node, entries)
            continue
        if section not in _SCHEMA:
            raise node.error(section, f"unknown section '{section}'{did_you_mean(section, _SCHEMA)}")
        if not isinstance(entries, dict):
            raise node.error(section, "expected a mapping of parameters")
        for key, raw in entries.items():
            path = f"{section}.{key}"
            spec = _SCHEMA[section].get(key)
            if spec is None:
                raise node.error(path, f"unknown key '{key}'{did_you_mean(key, _SCHEMA[section])}")
            fname, unit, bound = spec
            values[fname] = _convert(node, path, raw, unit, bound)
    missing = [f"{s}.{k}" for s, ent in _SCHEMA.items() for k, (f, _, _) in ent.items()
               if f not in values]
    if missing:
        raise node.error("", f"missing key(s): {', '.join(missing)}")
    return Vehicle(**values, source=node.file, hifi=hifi)


def _convert(node: Node, path: str, raw, unit: str, bound: str):
    if unit == "int":
        if isinstance(raw, bool) or not isinstance(raw, int):
            raise node.error(path, f"expected an integer count, got {raw!r}")
        value = raw
    else:
        try:
            value = parse_quantity(raw, unit or "dimensionless")
        except UnitParseError as exc:
            raise node.error(path, str(exc)) from None
    if bound == ">0" and not value > 0:
        raise node.error(path, f"must be positive, got {raw!r}")
    if bound == ">=0" and not value >= 0:
        raise node.error(path, f"must not be negative, got {raw!r}")
    if not math.isfinite(value):
        raise node.error(path, f"must be finite, got {raw!r}")
    if path == "chassis.ground_angle" and value > math.pi:
        raise node.error(path, f"a tilt beyond 180 deg never reaches the ground, got {raw!r}")
    return value


@lru_cache(maxsize=1)
def builtin_vehicle_document() -> Node:
    """The shipped nominal vehicle file, parsed once per process (a campaign sample that
    varies the vehicle merges its values into a copy of it). Do not modify: copy its
    ``value`` first."""
    text = resources.files("verifier").joinpath("data", DEFAULT_VEHICLE).read_text("utf-8")
    return load_yaml_text(text, f"<builtin {DEFAULT_VEHICLE}>")


@lru_cache(maxsize=1)
def _nominal_vehicle() -> Vehicle:
    return vehicle_from_node(builtin_vehicle_document())


def load_vehicle(path: str | Path | None = None) -> Vehicle:
    """Load a vehicle file; ``None`` loads the nominal vehicle shipped with the package
    (built once per process: a Vehicle is immutable)."""
    if path is None:
        return _nominal_vehicle()
    return vehicle_from_node(load_yaml(path))


def vehicle_parameter_names() -> list[str]:
    """Names of the vehicle's parameters (fields of :class:`Vehicle` but ``source`` and
    ``hifi``)."""
    return [f.name for f in fields(Vehicle) if f.name not in ("source", "hifi")]


def hifi_parameters(vehicle: Vehicle) -> HiFi:
    """The vehicle's ``hifi:`` values, or those of the nominal vehicle file when it has none."""
    if vehicle.hifi is not None:
        return vehicle.hifi
    nominal = load_vehicle()
    assert nominal.hifi is not None
    return nominal.hifi


__all__ = ["Vehicle", "HiFi", "hifi_parameters", "load_vehicle", "vehicle_from_node", "InputError"]
