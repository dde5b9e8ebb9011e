"""Every package's exports: none takes the name of a submodule
(``spaceslew.studies.compare`` would otherwise be a function on first access and the
module once imported)."""

from __future__ import annotations

import importlib
import pkgutil

import pytest

import spaceslew

PACKAGES = sorted(
    name for _, name, is_package in pkgutil.walk_packages(spaceslew.__path__, "spaceslew.")
    if is_package
)  # fmt: skip


@pytest.mark.parametrize("package", ["spaceslew", *PACKAGES])
def test_no_export_is_named_like_a_submodule(package):
    module = importlib.import_module(package)
    exports = set(getattr(module, "_EXPORTS", {})) | set(getattr(module, "__all__", ()))
    submodules = {name for _, name, _ in pkgutil.iter_modules(module.__path__)}
    assert not exports & submodules, sorted(exports & submodules)
