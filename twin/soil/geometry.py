"""Geometry of contact between the scoop and the soil (spec §1–2), vectorised over θ.

Frame A: origin on the rotation axis, x horizontal (tip direction at the lowest point), z up.
The soil surface is z = −h0; β = π/2 − θ; the tip is at r(−sin β, −cos β).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

STAGES = ("S-A", "A-B", "B-C", "C-D")


@dataclass(frozen=True)
class Contact:
    """Angles (rad) and depth (m) of the contact at each θ sample; arrays broadcast to θ's shape."""

    theta: np.ndarray
    beta: np.ndarray        # β = β_tip
    h0: np.ndarray          # axis height above the soil (may vary per sample in the closed loop)
    depth: np.ndarray       # d = max(0, r cos β − h0)
    beta_surf: np.ndarray   # arccos(h0/r), 0 when h0 ≥ r (no contact)
    beta_tail: np.ndarray   # β + l/r
    beta_s: np.ndarray      # start of the collected soil: clip(β, −β_surf, β_surf)
    beta_e: np.ndarray      # end of the collected soil: β_surf
    beta_i1: np.ndarray     # side walls in soil: max(β, −β_surf) ...
    beta_i2: np.ndarray     # ... to min(β_tail, β_surf); empty when β_i2 ≤ β_i1
    stage: np.ndarray       # index into STAGES

    def take(self, idx: np.ndarray) -> "Contact":
        """The samples ``idx`` only (to integrate where there is something to integrate)."""
        return Contact(*(getattr(self, f.name)[idx] for f in fields(self)))


def contact(theta: np.ndarray, r: float, h0: float | np.ndarray, l: float) -> Contact:
    """Contact geometry at excavation angles θ (spec §2)."""
    theta = np.asarray(theta, dtype=float)
    h0 = np.broadcast_to(np.asarray(h0, dtype=float), theta.shape)
    beta = 0.5 * np.pi - theta
    beta_surf = np.arccos(np.clip(h0 / r, -1.0, 1.0))
    depth = np.maximum(0.0, r * np.cos(beta) - h0)
    beta_tail = beta + l / r
    beta_s = np.clip(beta, -beta_surf, beta_surf)
    beta_i1 = beta_s
    beta_i2 = np.maximum(np.minimum(beta_tail, beta_surf), beta_i1)
    th0 = 0.5 * np.pi - beta_surf
    th2 = 0.5 * np.pi + beta_surf
    stage = np.where(theta < th0, 0, np.where(theta < 0.5 * np.pi, 1, np.where(theta < th2, 2, 3)))
    return Contact(theta, beta, h0, depth, beta_surf, beta_tail, beta_s, beta_surf, beta_i1, beta_i2, stage)


def stage_names(stage: np.ndarray) -> np.ndarray:
    """Stage indices → 'S-A', 'A-B', 'B-C', 'C-D'."""
    return np.asarray(STAGES, dtype=object)[np.asarray(stage)]


def stage_angles(r: float, h0: float) -> tuple[float, float, float]:
    """θ0 (A, entry), θ1 (B, deepest), θ2 (C, emergence) in radians (spec §2)."""
    bs = float(np.arccos(np.clip(h0 / r, -1.0, 1.0)))
    return 0.5 * np.pi - bs, 0.5 * np.pi, 0.5 * np.pi + bs
