"""Studies of many runs: the parallel runner, the law comparison (``compare``), the tuner
(``tune``), the robustness study, the MuJoCo-versus-modal cross-validation (``validate``),
the limits study (``limits``) and the study figures, and Monte Carlo campaigns of batched
runs (``campaign_spec``, ``campaign``, ``batched``). A lazy export never takes a
submodule's name (``spaceslew.studies.compare`` is the module; its function is
``spaceslew.studies.compare.compare``).
"""

from spaceslew._exports import lazy_exports

_EXPORTS = {
    "run_parallel": "spaceslew.studies.parallel",
    "study": "spaceslew.studies.robustness",
    "load_spec": "spaceslew.studies.campaign_spec",
    "CampaignSpec": "spaceslew.studies.campaign_spec",
    "run_campaign": "spaceslew.studies.campaign",
    "batch_metrics": "spaceslew.studies.batched",
}

__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(__name__, _EXPORTS)
