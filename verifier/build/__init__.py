"""Generate, compile and package the FMI 2.0 co-simulation FMUs of the closed loop.

``build_fmus(vehicle=None, design=None, out_dir="fmus/build") -> {name: Path}`` is the entry
point; ``verify build`` is its command line.
"""

from .builder import MODELS, build_fmu, build_fmus, fmu_files, model_spec
from .compiler import find_compiler
from .spec import InternalField, ModelSpec, Variable

__all__ = ["MODELS", "build_fmu", "build_fmus", "fmu_files", "model_spec", "find_compiler",
           "InternalField", "ModelSpec", "Variable"]
