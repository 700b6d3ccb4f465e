"""Neutral robot models: schema, loader, rigid kinematics (pinocchio), planar linkage, motion."""

from .loader import DEFAULT_MODEL, bundled_models, json_schema, load_model, model_hash, parse_model
from .schema import RobotModel

__all__ = ["DEFAULT_MODEL", "RobotModel", "bundled_models", "json_schema", "load_model", "model_hash", "parse_model"]
