"""Vehicle model of section III: nonlinear dynamics (eqs 14-21) and LTI model (eqs 24-29)."""

from .linear import linearize, measurement_matrix, measurement_matrix_paper, transfer_function
from .nonlinear import f, mass_matrix

__all__ = ["f", "mass_matrix", "linearize", "measurement_matrix", "measurement_matrix_paper",
           "transfer_function"]
