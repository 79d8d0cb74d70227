"""One call for a whole force curve: every component of the seed's model at every θ (spec §1–5)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from twin.scene import COMPONENTS, Scene
from twin.soil import regions
from twin.soil.geometry import Contact, contact
from twin.soil.params import SoilParams
from twin.soil.wedge import Wedge, soil_weight, wall_shear_pair, wedge


@dataclass(frozen=True)
class SoilForces:
    """The soil's force on the scoop over N θ samples, frame A (spec §1).

    f[:, k] is component F(k+1) as (x, z) in N (zero where the scene does not list it); Mk[:, k] its moment
    about the axis (N·m, +ŷ); F and M the sums.
    """

    contact: Contact
    wedge: Wedge | None
    f: np.ndarray      # (N, 7, 2)
    Mk: np.ndarray     # (N, 7)
    computed: tuple[str, ...]

    @property
    def F(self) -> np.ndarray:
        return self.f.sum(axis=1)

    @property
    def M(self) -> np.ndarray:
        return self.Mk.sum(axis=1)

    @property
    def magnitude(self) -> np.ndarray:
        """|F|, the resultant the seed plots."""
        return np.hypot(*self.F.T)

    @property
    def W(self) -> np.ndarray:
        return self.wedge.W if self.wedge is not None else np.zeros_like(self.contact.theta)

    @property
    def P(self) -> np.ndarray:
        return self.wedge.P if self.wedge is not None else np.zeros_like(self.contact.theta)

    @property
    def wedge_valid(self) -> np.ndarray:
        return self.wedge.valid if self.wedge is not None else np.ones(self.contact.theta.shape, bool)


def evaluate(p: SoilParams, theta: np.ndarray, h0: float | np.ndarray | None = None) -> SoilForces:
    """Evaluate the components ``p.components`` at excavation angles θ (rad); h0 overrides the axis height
    per sample (the closed loop passes the scoop's actual height). Unlisted components are not computed."""
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    if h0 is not None and not np.all(np.asarray(h0) > 0.0):
        raise ValueError("soil model: the axis height h0 must be > 0 (the axis above the soil, spec §2)")
    c = contact(theta, p.r_m, p.h0_m if h0 is None else h0, p.l_m)
    want = set(p.components)
    N = theta.shape[0]
    f = np.zeros((N, 7, 2))
    Mk = np.zeros((N, 7))
    inner, outer = (wall_shear_pair(c, p, inner=bool(want & {"F1", "F4"}), outer="F3" in want)
                    if want & {"F1", "F3", "F4"} else (None, None))
    wg = wedge(c, p, inner) if "F1" in want else None
    W = wg.W if wg is not None else (soil_weight(c, p) if "F7" in want else None)
    lam = regions.backplate_share(c, p) if want & {"F1", "F7"} else None
    parts = {
        "F1": lambda: regions.f1_inner_bottom(c, p, wg, lam),
        "F2": lambda: regions.f2_outer_bottom(c, p),
        "F3": lambda: regions.f_side_walls(outer, p),
        "F4": lambda: regions.f_side_walls(inner, p),
        "F5": lambda: regions.f5_cutting_edge(c, p),
        "F6": lambda: regions.f6_side_edges(c, p),
        "F7": lambda: regions.f7_back_plate(c, p, W, lam),
    }
    for k, name in enumerate(COMPONENTS):
        if name in want:
            f[:, k], Mk[:, k] = parts[name]()
    return SoilForces(c, wg, f, Mk, tuple(n for n in COMPONENTS if n in want))


def evaluate_scene(scene: Scene, theta: np.ndarray) -> SoilForces:
    """:func:`evaluate` with the scene's parameters."""
    return evaluate(SoilParams.from_scene(scene), theta)
