"""Reference models, numpy/scipy only: the paper's modal model (Hermite finite elements of
hub and beams, mass-normalised modes), the closed-form frequency equation, the modal
integrators (exact ZOH, RK4), the rotating-beam correction, modal projection, and the
rigid two-body dynamics of R2P2.
"""

from spaceslew._exports import lazy_exports

_EXPORTS = {
    "ModalModel": "spaceslew.reference.modal",
    "HubBeamSystem": "spaceslew.reference.modal",
    "build_modal_model": "spaceslew.reference.modal",
    "antisymmetric_frequencies_hz": "spaceslew.reference.frequency_equation",
    "ModalPlant": "spaceslew.reference.modal_plant",
    "RotatingModalModel": "spaceslew.reference.rotating",
    "RotatingModalPlant": "spaceslew.reference.rotating",
    "build_rotating_model": "spaceslew.reference.rotating",
    "modal_to_basis": "spaceslew.reference.projection",
    "projector": "spaceslew.reference.projection",
    "RK4_STABILITY_LIMIT": "spaceslew.reference.rk4",
    "rk4_substeps": "spaceslew.reference.rk4",
    "RigidTwoBody": "spaceslew.reference.two_body",
}

__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)
