"""The simulated real robot — the only layer that reads a plant profile.

    from bcfe_tools.plant import Plant, load_profile, Scene, Plate, Push, Measurement
    plant = Plant(load_robot("indy7"), load_profile("indy7_default"), seed=0)
    m = plant.reset(q0); m = plant.step(tau_cmd)

See docs/plant.md for the physics, the sensors and every profile key.
"""
from bcfe_tools.plant.plant import Measurement, Plant
from bcfe_tools.config.profile import (
    Effects,
    JointTruth,
    PlateMaterial,
    Profile,
    Sensors,
    Thermal,
    bundled_profiles,
    load_profile,
)
from bcfe_tools.plant.scene import Plate, Push, Scene

__all__ = [
    "Effects",
    "JointTruth",
    "Measurement",
    "Plant",
    "Plate",
    "PlateMaterial",
    "Profile",
    "Push",
    "Scene",
    "Sensors",
    "Thermal",
    "bundled_profiles",
    "load_profile",
]
