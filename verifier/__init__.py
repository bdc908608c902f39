"""Model-in-the-loop verification of a self-balancing two-wheeled robot.

Pipeline: vehicle -> model -> design -> fmus (build) -> system (SSP) -> master -> log (MCAP)
-> requirements -> report.
"""

__version__ = "0.1.0"

#: the facade (:mod:`verifier.api`) and the unit-aware checks (:mod:`verifier.check`), loaded
#: on first use so that ``import verifier`` stays cheap for the command line
_LAZY = {"controller_design": "api", "simulate": "api", "verify": "api", "check": None,
         "read_log": "log"}


def __getattr__(name):
    import importlib
    if name not in _LAZY:
        raise AttributeError(f"module 'verifier' has no attribute {name!r}")
    module = importlib.import_module(f"verifier.{_LAZY[name] or name}")
    return module if _LAZY[name] is None else getattr(module, name)
