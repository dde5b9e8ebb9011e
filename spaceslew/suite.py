"""The dm_control suite of spaceslew: every task of every domain, by name.

An explicit aggregator in the manner of ``dm_control.suite``: it imports each domain's
task module and builds :data:`SUITE` from their own registries. A domain module never
imports this one, so the registry cannot form an import cycle.

Domains (module: tasks):

* :mod:`spaceslew.sim.task` (the flexible spacecraft, tag ``"paper"``):
  ``rest_to_rest``, ``motion_to_rest``, ``accelerating_target``;
* :mod:`spaceslew.r2p2.task` (the two-body system, tag ``"r2p2"``):
  ``r2p2_synchronized``, ``r2p2_flexible_only``.
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

from dm_control.rl import control
from dm_control.utils import containers

from spaceslew.errors import ParameterError
from spaceslew.r2p2 import task as r2p2_task
from spaceslew.sim import task as spacecraft_task

__all__ = ["DOMAINS", "SUITE", "load", "task_names"]

#: Domain name -> its task module (each has a ``SUITE`` of its own).
DOMAINS: dict[str, ModuleType] = {"spacecraft": spacecraft_task, "r2p2": r2p2_task}


def _aggregate(domains: dict[str, ModuleType]) -> containers.TaggedTasks:
    suite = containers.TaggedTasks()
    for module in domains.values():
        tasks = module.SUITE
        for name, factory in tasks.items():
            if name in suite:
                raise ParameterError(f"task {name!r} is defined by two domains")
            tags = [tag for tag in tasks.tags() if name in tasks.tagged(tag)]
            suite.add(*tags)(factory)
    return suite


#: Every task by name, with its domain's tags (``SUITE.tagged("r2p2")``).
SUITE = _aggregate(DOMAINS)


def task_names() -> list[str]:
    """Every registered task, sorted."""
    return sorted(SUITE)


def load(task_name: str, **kwargs: Any) -> control.Environment:
    """Build a registered task by name (dm_control style: ``load("rest_to_rest")``)."""
    if task_name not in SUITE:
        raise ParameterError(f"unknown task {task_name!r}; available tasks: {task_names()}")
    return SUITE[task_name](**kwargs)
