"""Studies of many runs: the parallel runner, the law comparison, the tuner, the robustness
study, the MuJoCo-versus-modal cross-validation, the limits study and the study figures.
"""

from spaceslew._exports import lazy_exports

_EXPORTS = {
    "run_parallel": "spaceslew.studies.parallel",
    "compare": "spaceslew.studies.compare",
    "tune": "spaceslew.studies.tune",
    "study": "spaceslew.studies.robustness",
    "validate": "spaceslew.studies.validate",
    "limits": "spaceslew.studies.limits",
}

__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)
