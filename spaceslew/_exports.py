"""Lazy public names of a subpackage (PEP 562): ``from spaceslew.sim import run`` imports
``spaceslew.sim.simulate`` only when the name is first read, so importing one light module
of a package (``spaceslew.models.timestep``) never pays for MuJoCo or dm_control."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_exports(package: str, exports: Mapping[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` resolving ``name`` from the module ``exports[name]``."""

    def __getattr__(name: str) -> Any:  # noqa: N807 (the module hook PEP 562 names)
        if name not in exports:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(exports[name]), name)

    return __getattr__
