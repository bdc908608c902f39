"""Controller design, sections V and VI, plus the discrete LQG of the controller FMU.

``design_controller(vehicle, inputs)`` runs the whole chain of Fig 20 stages 2-4 and returns a
:class:`Design` holding every intermediate result; ``Design.to_dict()`` is what
``verify design --format json`` prints.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np

from ..model.linear import linearize, measurement_matrix, measurement_matrix_paper, transfer_function
from ..errors import InputError
from ..vehicle import Vehicle, load_vehicle
from .discrete import closed_loop_matrix, dlqr, zoh
from .inputs import DesignInputs, design_inputs_from_mapping
from .kalman import kalman_continuous, kalman_discrete, measurement_variances, process_noise
from .lqr import bryson_weights, lqr, placement

__all__ = ["Design", "DesignError", "DesignInputs", "design_controller", "design_inputs_from_mapping",
           "bryson_weights"]


@dataclass
class Design:
    """Results of :func:`design_controller`. Arrays are NumPy; SI units throughout."""

    vehicle: Vehicle
    inputs: DesignInputs
    A: np.ndarray            #: eq 28, 4x4
    B: np.ndarray            #: eq 28, 4x2 (T_w, T_d)
    open_loop_poles: np.ndarray
    tf_num: np.ndarray       #: eq 29 numerator, highest power first
    tf_den: np.ndarray       #: eq 29 denominator
    controllable_rank: int   #: rank of eq 41
    observable_rank: int     #: rank of eq 51 with the measurements of eq 52
    observable_rank_without_x: int  #: rank when x_t is not measured (section VI-A)
    Q: np.ndarray
    R: np.ndarray
    K_lqr: np.ndarray        #: eq 49, shape (4,)
    lqr_poles: np.ndarray
    K_place: np.ndarray      #: eq 43, shape (4,)
    C: np.ndarray            #: measurement matrix used by the estimator, 3x4 (SI)
    Rv: np.ndarray           #: continuous process-noise intensity
    Rw: np.ndarray           #: continuous measurement-noise intensity
    L: np.ndarray            #: continuous Kalman gain, 4x3
    kalman_poles: np.ndarray
    period: float
    Ad: np.ndarray
    Bd: np.ndarray           #: shape (4,)
    K: np.ndarray            #: discrete LQR gain, shape (4,)
    M: np.ndarray            #: discrete Kalman measurement-update gain, 4x3
    Qd: np.ndarray
    Rd: np.ndarray           #: per-sample measurement variances
    discrete_poles: np.ndarray  #: eigenvalues of plant (x) estimator, 8
    extra: dict = field(default_factory=dict)

    @property
    def controllable(self) -> bool:
        return self.controllable_rank == self.A.shape[0]

    @property
    def observable(self) -> bool:
        return self.observable_rank == self.A.shape[0]

    @property
    def discrete_stable(self) -> bool:
        return bool(np.all(np.abs(self.discrete_poles) < 1.0))

    def to_dict(self) -> dict:
        """JSON-ready dict (complex numbers as [re, im] pairs)."""
        return {
            "vehicle": self.vehicle.source,
            "open_loop_poles": _c(self.open_loop_poles),
            "transfer_function": {"num": _r(self.tf_num), "den": _r(self.tf_den),
                                  "input": "T_w [N m]", "output": "x_t [m]"},
            "controllable": self.controllable,
            "controllability_rank": self.controllable_rank,
            "observable": self.observable,
            "observability_rank": self.observable_rank,
            "observability_rank_without_x_t": self.observable_rank_without_x,
            "lqr": {"Q": _r(self.Q), "R": _r(self.R), "K": _r(self.K_lqr),
                    "closed_loop_poles": _c(self.lqr_poles)},
            "placement": {"K": _r(self.K_place), "pole": self.inputs.placement_pole},
            "kalman": {"C": _r(self.C), "Rv": _r(self.Rv), "Rw": _r(self.Rw), "L": _r(self.L),
                       "poles": _c(self.kalman_poles)},
            "discrete": {"period": self.period, "Ad": _r(self.Ad), "Bd": _r(self.Bd),
                         "K": _r(self.K), "L": _r(self.M), "Qd": _r(self.Qd), "Rd": _r(self.Rd),
                         "closed_loop_poles": _c(self.discrete_poles),
                         "stable": self.discrete_stable},
        }


def _r(a) -> list:
    return np.asarray(a, dtype=float).tolist()


def _c(a) -> list:
    a = np.asarray(a, dtype=complex)
    order = np.lexsort((a.imag, a.real))
    return [[float(z.real), float(z.imag)] for z in a[order]]


def _clean(coeffs: np.ndarray, rel: float = 1e-9) -> np.ndarray:
    """Zero the round-off residue of ss2tf (e.g. 1e-12 s terms of an exact zero coefficient)."""
    coeffs = np.asarray(coeffs, dtype=float)
    scale = np.max(np.abs(coeffs)) if coeffs.size else 1.0
    return np.where(np.abs(coeffs) < rel * scale, 0.0, coeffs)


class DesignError(InputError):
    """The design equations have no solution for these vehicle and design inputs."""


def design_controller(vehicle: Vehicle | None = None, inputs: DesignInputs | None = None) -> Design:
    """Run the design chain, see :func:`_design`; a numerical failure (no stabilising Riccati
    solution, a singular discretisation) is a :class:`DesignError` naming the inputs."""
    v = vehicle or load_vehicle()
    inp = inputs or DesignInputs()
    try:
        design = _design(v, inp)
        for name in ("K", "M", "Ad", "Bd", "K_lqr", "L"):
            if not np.all(np.isfinite(getattr(design, name))):
                raise ValueError(f"{name} is not finite")
        return design
    except InputError:
        raise
    except Exception as exc:  # slycot, scipy.linalg, numpy and control raise assorted types
        why = " ".join(str(exc).split())[:300] or type(exc).__name__
        raise DesignError(f"the controller design fails for this vehicle and these design "
                          f"inputs (period {inp.period:g} s): {why}", file=v.source) from None


def _design(v: Vehicle, inp: DesignInputs) -> Design:
    """Run the design chain for ``vehicle`` (default: the nominal vehicle) with ``inputs``.

    Stages: LTI model (eq 28) -> open-loop poles, eq 29, ranks of eqs 41/51 -> Bryson LQR
    (eqs 44-49) and pole placement (eq 43) -> continuous Kalman filter (eqs 56-61) -> ZOH model,
    discrete LQR and discrete Kalman gain at ``inputs.period``, stability of plant (x) estimator.
    """
    A, B = linearize(v)
    B1 = B[:, :1]

    tf = transfer_function(v)
    num, den = _clean(tf.num[0][0]), _clean(tf.den[0][0])

    C = measurement_matrix(v)
    ctrb = np.linalg.matrix_rank(control.ctrb(A, B1))
    obsv = np.linalg.matrix_rank(control.obsv(A, measurement_matrix_paper(v)))
    obsv_no_x = np.linalg.matrix_rank(control.obsv(A, measurement_matrix_paper(v)[1:]))

    Q, R = bryson_weights(inp.x_max, inp.u_max, inp.alpha, inp.beta)
    K_lqr, lqr_poles = lqr(A, B1, Q, R)
    K_place = placement(A, B1, inp.placement_pole)

    # Noise: per-sample variances at the controller rate; a continuous filter sees the
    # equivalent white-noise intensity sigma^2 * period.
    Rd = np.diag(measurement_variances(v, 1.0 / inp.period, inp.accel_motion_std))
    Rv = process_noise(inp.process_noise)
    Rw = Rd * inp.period
    L, kalman_poles = kalman_continuous(A, C, Rv, Rw)

    Ad, Bd = zoh(A, B1, inp.period)
    K = dlqr(Ad, Bd, Q, R, inp.period)
    Qd = Rv * inp.period  # first-order discretisation of the process noise
    M, P = kalman_discrete(Ad, C, Qd, Rd)
    cl = closed_loop_matrix(Ad, Bd, K, M, C)
    discrete_poles = np.linalg.eigvals(cl)

    return Design(
        vehicle=v, inputs=inp, A=A, B=B, open_loop_poles=np.linalg.eigvals(A),
        tf_num=num, tf_den=den, controllable_rank=int(ctrb), observable_rank=int(obsv),
        observable_rank_without_x=int(obsv_no_x), Q=Q, R=R, K_lqr=K_lqr.ravel(),
        lqr_poles=np.linalg.eigvals(A - B1 @ K_lqr), K_place=K_place.ravel(), C=C, Rv=Rv, Rw=Rw, L=L,
        kalman_poles=kalman_poles, period=inp.period, Ad=Ad, Bd=Bd.ravel(), K=K.ravel(), M=M,
        Qd=Qd, Rd=Rd, discrete_poles=discrete_poles, extra={"P": P},
    )
