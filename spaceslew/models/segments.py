"""Segment counts of the MuJoCo models: the canonical defaults and the limit.

A module of constants with no import of MuJoCo, so the command line can state them in
its help without loading the simulator (:mod:`spaceslew.cli.common`).
"""

from __future__ import annotations

__all__ = ["DEFAULT_N_SEGMENTS", "MAX_N_SEGMENTS", "R2P2_DEFAULT_N_SEGMENTS"]

#: Segments per appendage of the canonical spacecraft model: the smallest count whose
#: default (per-hinge) springs meet the error budget on both test spacecraft (modes 1-3
#: within 0.1 %, |V'| within 1 %, every ``validate`` check passing and no worse than the
#: single-factor N = 20 reference model): models/README.md, "Segment count";
#: scripts/segment_study.py --validate.
DEFAULT_N_SEGMENTS = 14

#: Segments per appendage of the canonical R2P2 model (stiffer, shorter beams: flexible
#: frequencies within 0.23-0.8 % of the N -> infinity extrapolation, models/README.md).
R2P2_DEFAULT_N_SEGMENTS = 10

#: Most segments per appendage a model may have: stepping cost grows about as N^3 and
#: the timestep as 1/N^2 (N = 40 already runs ~2.3 s per simulated second).
MAX_N_SEGMENTS = 200
