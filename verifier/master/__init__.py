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

from importlib import import_module

#: public name -> module; imported on first use, so that the parts of the master that
#: import nothing else (the schemes, the status enums, the order rules) can be imported by
#: the scenario parser without importing the run, which needs the scenario
_LAZY = {"simulate": ".run", "RunResult": ".run", "default_ssp": ".run",
         "model_parameters": ".run", "export_ssp": ".export",
         "export_scenario_ssp": ".export", "Signal": "..log.data", "Event": "..log.data"}

__all__ = list(_LAZY)


def __getattr__(name):
    if name in _LAZY:
        return getattr(import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
