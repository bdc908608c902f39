"""The project's FMU models: one registry, read by the builder (which folder holds a model's
spec and C source) and by the closed loop (which instance each model is).

Adding a model means a folder ``fmus/<folder>/`` (``spec.py`` and ``model.c``) and one entry
here.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

#: the ``fmus/`` source folder (model folders and the shared glue)
FMUS_DIR = Path(__file__).resolve().parents[2] / "fmus"


@dataclass(frozen=True)
class FmuModel:
    """One FMU model: ``name`` is its model identifier and file stem, ``folder`` its source
    folder under ``fmus/``, ``instance`` its instance name in the closed loop and
    ``replaces`` the model it stands in for there (PlantHiFi is the ``plant`` of the
    high-fidelity loop), None for the models of the default loop."""

    name: str
    folder: str
    instance: str
    replaces: str | None = None

    @property
    def source_dir(self) -> Path:
        return FMUS_DIR / self.folder


#: model name -> :class:`FmuModel`, in build order
MODELS: dict[str, FmuModel] = {m.name: m for m in (
    FmuModel("Plant", "plant", "plant"),
    FmuModel("Sensors", "sensors", "sensors"),
    FmuModel("Controller", "controller", "controller"),
    FmuModel("Scenario", "scenario", "scenario"),
    FmuModel("PlantHiFi", "plant_hifi", "plant", replaces="Plant"),
)}
