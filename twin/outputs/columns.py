"""The `twin forces` columns (interfaces.md), shared by `twin forces` and `twin run`'s soil.csv."""

from __future__ import annotations

import numpy as np

from twin.soil.geometry import stage_names
from twin.soil.model import SoilForces


def force_columns(sf: SoilForces) -> dict[str, np.ndarray]:
    """theta_deg, beta_deg, depth_m, stage, wedge_valid, P_N, W_N, F1_x_N … F7_z_N, Fx_N, Fz_N, M_Nm."""
    c = sf.contact
    cols: dict[str, np.ndarray] = {
        "theta_deg": np.degrees(c.theta),
        "beta_deg": np.degrees(c.beta),
        "depth_m": c.depth,
        "stage": stage_names(c.stage),
        "wedge_valid": sf.wedge_valid,
        "P_N": sf.P,
        "W_N": sf.W,
    }
    for k in range(7):
        cols[f"F{k + 1}_x_N"] = sf.f[:, k, 0]
        cols[f"F{k + 1}_z_N"] = sf.f[:, k, 1]
    F = sf.F
    cols["Fx_N"], cols["Fz_N"], cols["M_Nm"] = F[:, 0], F[:, 1], sf.M
    cols["F_N"] = sf.magnitude
    return cols
