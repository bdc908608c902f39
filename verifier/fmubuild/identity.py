"""How the FMUs this package builds name their maker (``generationTool`` in the model
description): kept apart from the generator so that the master can recognise its own FMUs
without importing the generator (see :mod:`verifier.master.pool`)."""

GENERATION_TOOL = "balance-verifier FMU builder"
