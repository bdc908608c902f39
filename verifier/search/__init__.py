"""Searches over many runs: falsification of requirements and tuning of the design.

Pipeline: :mod:`.space` (the bounded inputs, mapped to the unit cube) ->
:mod:`.robustness` (margins normalised by their tolerances) -> :mod:`.batch` (a batch of
points evaluated by parallel simulations) -> :mod:`.optimizers` (CMA-ES and the uniform
baseline, batch by batch) -> :mod:`.falsify` (trials and ARCH-COMP statistics) and
:mod:`.tune` (design inputs that maximise the smallest normalised margin).
"""
