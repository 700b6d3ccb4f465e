"""The Exudyn backend: the robot as geometrically exact ANCF cable beams (ObjectANCFCable2D)."""

from .simulator import ExudynSimulator

__all__ = ["ExudynSimulator"]
