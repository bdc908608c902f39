"""Co-simulation master: fixed-step Jacobi and Gauss-Seidel over FMI 2.0 co-simulation FMUs
described by an SSP 1.0 system, logging to MCAP.

``simulate(scenario, ssp=..., log=...) -> RunResult``; see :mod:`verifier.master.run`.
The parts: validation and parameters (:mod:`.checks`), the algorithm - plan, scheme, order,
initialization, kernel - (:mod:`.algorithm`, :mod:`.plan`, :mod:`.graph` for the
Gauss-Seidel order rule, :mod:`.kernel` the compiled loop, :mod:`.loop` the Python reference
loop), and the observers (:mod:`.observers`: the log writer, the recorder). What is specific
to the balancing robot - the default system, parameters from a vehicle or design, the
controller re-derived at another period, the ``plant.fallen`` stop - is in
:mod:`verifier.system.closed_loop`.
"""

from ..log.data import Event, Signal
from .export import export_scenario_ssp, export_ssp
from .run import RunResult, default_ssp, model_parameters, simulate

__all__ = ["simulate", "RunResult", "Signal", "Event", "export_ssp", "export_scenario_ssp", "default_ssp",
           "model_parameters"]
