"""Prescribed motions: the paper's circular wrist path (Eq. 24) and motor-angle profiles."""

from __future__ import annotations

import numpy as np

from .schema import CircleTrajectory, MotorProfile


def circle_path(traj: CircleTrajectory, t, radius: float | None = None, omega: float | None = None):
    """Wrist target of Eq. (24) in global coordinates: ``p, dp, ddp`` each of shape (N, 3).

    X = x0 − R sin ωt, Y = y0, Z = z0 − R cos ωt, with p0 = (x0, y0, z0) = start + (0, 0, R)."""
    t = np.atleast_1d(np.asarray(t, float))
    R = traj.radius if radius is None else float(radius)
    w = traj.omega if omega is None else float(omega)
    x0, y0, zb = traj.start
    z0 = zb + R
    s, c = np.sin(w * t), np.cos(w * t)
    p = np.stack([x0 - R * s, np.full_like(t, y0), z0 - R * c], axis=1)
    dp = np.stack([-R * w * c, np.zeros_like(t), R * w * s], axis=1)
    ddp = np.stack([R * w * w * s, np.zeros_like(t), R * w * w * c], axis=1)
    return p, dp, ddp


def motor_profile(prof: MotorProfile, t, omega: float | None = None):
    """Angle, rate and acceleration of the profiled motor, each of shape (N,)."""
    t = np.atleast_1d(np.asarray(t, float))
    w = prof.omega if omega is None else float(omega)
    if prof.kind == "constant_speed":
        return w * t, np.full_like(t, w), np.zeros_like(t)
    Ts = prof.ramp_time
    k = 2 * np.pi / Ts
    up = t <= Ts
    ang = np.where(up, (w / Ts) * (t**2 / 2 + (np.cos(k * t) - 1) / k**2), w * (t - Ts / 2))
    rate = np.where(up, (w / Ts) * (t - np.sin(k * t) / k), w)
    acc = np.where(up, (w / Ts) * (1 - np.cos(k * t)), 0.0)
    return ang, rate, acc
