"""Generate, compile and package the FMI 2.0 co-simulation FMUs of the closed loop.

``build_fmus(vehicle=None, design=None, out_dir="fmus/build") -> {name: Path}`` is the entry
point; ``verify build`` is its command line.
"""

from importlib import import_module

#: public name -> submodule; imported on first use, so that a run which only needs the
#: compiler driver (the stepping kernel) does not import the FMU generator (design, units,
#: XML writers)
_LAZY = {"MODELS": "builder", "build_fmu": "builder", "build_fmus": "builder",
         "fmu_files": "builder", "model_spec": "builder", "find_compiler": "compiler",
         "InternalField": "spec", "ModelSpec": "spec", "Variable": "spec"}

__all__ = list(_LAZY)


def __getattr__(name):
    if name in _LAZY:
        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
