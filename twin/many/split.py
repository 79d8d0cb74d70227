"""The joint torque split into gravity, motion and soil (rigid-body dynamics; docs/sizing.md).

MuJoCo's equation of motion with the soil wrench w = (f, τ) applied at the scoop's COM
(``xfrc_applied``, world axes) is M(q) q̈ + C(q, q̇) q̇ + g(q) = τ + Jᵀ(q) w, with J the 6×6 Jacobian
of the scoop_com frame in world-aligned axes (linear velocity of the COM, angular velocity). So the
applied torque splits as

    τ = g(q)  +  [M(q) q̈ + C(q, q̇) q̇]  +  (−Jᵀ w)
        gravity     motion                  soil

evaluated with Pinocchio (``computeGeneralizedGravity``, ``rnea``, ``computeFrameJacobian``) from the
logged q, q̇, q̈ and applied wrench. The logged q̈ is the integrated one, (q̇_{k+1} − q̇_k)/dt, and the logged
torque the one that step applied (τ − dt·kd·q̈ under the implicit integrators, twin.sim.loop.effective_torque),
so the three terms sum to the logged torque up to the two engines' rounding (tests/test_size.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from twin import robot


@dataclass(frozen=True)
class Split:
    """Signed torques (N·m, one per joint) at one logged step."""

    gravity_Nm: np.ndarray
    motion_Nm: np.ndarray
    soil_Nm: np.ndarray
    tau_Nm: np.ndarray  # the logged (applied) torque

    @property
    def residual_Nm(self) -> np.ndarray:
        return self.gravity_Nm + self.motion_Nm + self.soil_Nm - self.tau_Nm


def split_at(res, k: int, pin_model) -> Split:
    """The split of the logged torque ``res.tau[k]`` (module docstring); ``pin_model`` of the same scene."""
    data = pin_model.createData()
    q, qd = res.q[k], res.qd[k]
    qdd = np.asarray(res.qacc[k], dtype=float)
    g = pin.computeGeneralizedGravity(pin_model, data, q).copy()
    full = pin.rnea(pin_model, data, q, qd, qdd).copy()
    fid = pin_model.getFrameId(robot.SCOOP_COM)
    J = pin.computeFrameJacobian(pin_model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
    soil = -J.T @ np.asarray(res.xfrc[k], dtype=float)
    return Split(g, full - g, soil, np.asarray(res.tau[k], dtype=float).copy())


def peak_splits(res, pin_model) -> tuple[np.ndarray, list[Split]]:
    """The step of each joint's peak |τ| and the split there (per joint j, its own step)."""
    kpk = np.abs(res.tau).argmax(axis=0)
    cache: dict[int, Split] = {}
    for k in kpk.tolist():
        if k not in cache:
            cache[k] = split_at(res, k, pin_model)
    return kpk, [cache[int(k)] for k in kpk]
