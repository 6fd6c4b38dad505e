"""crmsim: compound rotation modulation simulator for rotary semi-strapdown INS.

``crmsim.simulate(...)`` runs one simulation, ``crmsim.load(study_dir)`` reads a study's runs and
``crmsim.design(...)`` chooses a rotation scheme for an IMU, flights and motors (crmsim.api, docs/api.md);
all are imported on first use, so ``import crmsim`` stays cheap.
"""
__version__ = "0.5.0"

__all__ = ["simulate", "load", "design", "__version__"]


def __getattr__(name):
    if name in ("simulate", "load", "design"):
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module 'crmsim' has no attribute {name!r}")
