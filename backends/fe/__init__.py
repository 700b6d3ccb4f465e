"""The paper's own KED finite-element backend (numpy/scipy/numba)."""

from .simulator import FESimulator

__all__ = ["FESimulator"]
