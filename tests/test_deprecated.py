"""The old flat import paths (``hqts.solver``, ...) of :mod:`hqts._deprecated`."""

from __future__ import annotations

import importlib
import pickle
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from hqts._deprecated import MOVED

ROOT = Path(__file__).resolve().parents[1]


def _forget(name: str) -> None:
    """Drop the old name, so that the next import goes through the finder again."""
    sys.modules.pop(name, None)
    parent, _, child = name.rpartition(".")
    if parent in sys.modules:
        sys.modules[parent].__dict__.pop(child, None)


@pytest.mark.parametrize("old", sorted(MOVED))
def test_old_path_warns_and_is_the_new_module(old: str) -> None:
    new = importlib.import_module(MOVED[old])
    _forget(old)
    with pytest.warns(DeprecationWarning, match=rf"{old} is deprecated.*import {MOVED[old]}"):
        module = importlib.import_module(old)
    assert module is new
    assert module.__name__ == MOVED[old]
    assert module.__spec__ is not None and module.__spec__.name == MOVED[old]
    assert Path(module.__file__ or "").resolve().is_relative_to(ROOT / "hqts")


def test_from_import_forms_and_the_warning_points_at_the_importer() -> None:
    for name in ("hqts.solver", "hqts.instance", "hqts.jsonio"):
        _forget(name)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        from hqts.instance import Instance
        from hqts.solver import solve

        from hqts import jsonio  # noqa: F401
    assert [str(w.message).split()[0] for w in caught] == [
        "hqts.instance",
        "hqts.solver",
        "hqts.jsonio",
    ]
    assert all(w.filename == __file__ for w in caught)
    from hqts.model.instance import Instance as New
    from hqts.pipeline.solver import solve as new_solve

    assert Instance is New and solve is new_solve


def test_a_patch_through_the_old_path_is_seen_through_the_new(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        old = importlib.import_module("hqts.stop")
    monkeypatch.setattr(old, "MaxIterations", "patched")
    assert importlib.import_module("hqts.pipeline.stop").MaxIterations == "patched"


def test_pickles_name_the_new_path() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        old = importlib.import_module("hqts.routes")
    data = pickle.dumps(old.normalize_routes)
    assert b"hqts.model.routes" in data and b"hqts.routes\x94" not in data
    assert pickle.loads(data) is old.normalize_routes


def test_the_project_uses_no_old_path() -> None:
    """Import hqts, every module of it and the public API in a fresh interpreter, with the
    deprecation of an old path made an error."""
    code = (
        "import importlib, pkgutil, warnings\n"
        "warnings.filterwarnings('error', message='.* is deprecated and will be removed', "
        "category=DeprecationWarning)\n"
        "import hqts\n"
        "names = [m.name for m in pkgutil.walk_packages(hqts.__path__, 'hqts.')]\n"
        "for name in names:\n"
        "    if name != 'hqts.__main__':\n"
        "        importlib.import_module(name)\n"
        "for name in hqts.__all__:\n"
        "    getattr(hqts, name)\n"
        "print(len(names))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=600,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    assert int(out.stdout.split()[-1]) > 50


def test_the_benchmarks_and_tests_use_no_old_path() -> None:
    """No code of hqts/, tests/ or benchmarks/ names an old module path (comments and this
    file aside)."""
    import re

    pattern = re.compile(r"(?<![\w.])(" + "|".join(re.escape(o) for o in MOVED) + r")(?![\w])")
    me = Path(__file__).resolve()
    hits = []
    for folder in ("tests", "benchmarks", "hqts"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            if path.resolve() == me or path.name == "_deprecated.py" or "results" in path.parts:
                continue
            for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
                if pattern.search(line) and not line.lstrip().startswith("#"):
                    hits.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert hits == []
