"""The import paths of the modules that moved into sub-packages, kept for one release.

``import hqts.solver`` (or ``from hqts.instance import Instance``, ``from hqts import stop``)
still works: it warns with a :class:`DeprecationWarning` naming the new path and gives the
module that lives there, the same object (``hqts.solver is hqts.pipeline.solver``), so that a
monkeypatch on either name is seen through both. The module keeps its new ``__name__`` and
``__spec__``, so pickles (multiprocessing, dask) and numba's cache name the new path only.

:func:`install` puts :class:`MovedModuleFinder` on :data:`sys.meta_path`; ``hqts/__init__.py``
calls it. One table (:data:`MOVED`) instead of one shim file per old module.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import warnings
from collections.abc import Sequence
from types import ModuleType

#: Old path -> new path, for every module that moved (remove after one release).
MOVED: dict[str, str] = {
    "hqts.errors": "hqts.base.errors",
    "hqts.tolerances": "hqts.base.tolerances",
    "hqts.atomic": "hqts.base.atomic",
    "hqts.jsonio": "hqts.base.jsonio",
    "hqts.redact": "hqts.base.redact",
    "hqts.instance": "hqts.model.instance",
    "hqts.validation": "hqts.model.validation",
    "hqts.distances": "hqts.model.distances",
    "hqts.routes": "hqts.model.routes",
    "hqts.segments": "hqts.model.segments",
    "hqts.nearest": "hqts.model.nearest",
    "hqts.generator": "hqts.model.generator",
    "hqts.evaluation": "hqts.check.evaluation",
    "hqts.bks": "hqts.io.bks",
    "hqts.plot": "hqts.io.plot",
    "hqts.construction": "hqts.search.construction",
    "hqts.repair": "hqts.routing.repair",
    "hqts.solver": "hqts.pipeline.solver",
    "hqts.stop": "hqts.pipeline.stop",
    "hqts.cache": "hqts.pipeline.cache",
    "hqts.result": "hqts.pipeline.result",
    "hqts.cli.warmup": "hqts.pipeline.warmup",
}


class _Alias(importlib.abc.Loader):
    """Gives the module at the new path under the old name, with the new one's own spec."""

    def __init__(self, new: str) -> None:
        self.new = new
        self.own_spec: importlib.machinery.ModuleSpec | None = None

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        warnings.warn(
            f"{spec.name} is deprecated and will be removed in the next release; "
            f"import {self.new} instead",
            DeprecationWarning,
            stacklevel=2,  # past create_module; warnings skips importlib's own frames
        )
        module = importlib.import_module(self.new)
        self.own_spec = module.__spec__
        return module

    def exec_module(self, module: ModuleType) -> None:
        # importlib has just set ``module.__spec__`` to the old name's spec; give the module
        # its own back, so that pickling, reload and numba keep seeing the new path.
        module.__spec__ = self.own_spec


class MovedModuleFinder(importlib.abc.MetaPathFinder):
    """Finds the old paths of :data:`MOVED`, and nothing else."""

    def find_spec(
        self,
        fullname: str,
        path: Sequence[str] | None = None,
        target: ModuleType | None = None,
    ) -> importlib.machinery.ModuleSpec | None:
        new = MOVED.get(fullname)
        if new is None:
            return None
        return importlib.machinery.ModuleSpec(fullname, _Alias(new))


def install() -> None:
    """Put the finder first on :data:`sys.meta_path`, once."""
    if not any(isinstance(f, MovedModuleFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, MovedModuleFinder())
