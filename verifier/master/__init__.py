"""Co-simulation master: fixed-step Jacobi and Gauss-Seidel over FMI 2.0 co-simulation FMUs
described by an SSP 1.0 system, logging to MCAP.

``simulate(scenario, ssp=..., log=...) -> RunResult``; see :mod:`verifier.master.run`. The
Gauss-Seidel order rule is documented in :mod:`verifier.master.graph`, the loop in
:mod:`verifier.master.loop`.
"""

from ..log.data import Event, Signal
from .export import export_scenario_ssp, export_ssp
from .run import RunResult, default_ssp, model_parameters, simulate

__all__ = ["simulate", "RunResult", "Signal", "Event", "export_ssp", "export_scenario_ssp", "default_ssp",
           "model_parameters"]
