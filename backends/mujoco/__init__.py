"""The MuJoCo 4 backend: the robot as a hinge chain of rigid pieces (pseudo-rigid-body model)
built with ``mujoco.MjSpec``; see docs/mujoco.md."""

from .simulator import MujocoSimulator

__all__ = ["MujocoSimulator"]
