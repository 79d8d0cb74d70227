"""The seed's analytical soil–scoop force model (shared/spec/soil_model.md).

`evaluate(params, theta)` gives every force of the model over a whole curve in one call.
"""

from twin.soil.geometry import Contact, contact, stage_names
from twin.soil.model import SoilForces, evaluate, evaluate_scene
from twin.soil.params import SoilParams

__all__ = ["Contact", "contact", "stage_names", "SoilForces", "evaluate", "evaluate_scene", "SoilParams"]
