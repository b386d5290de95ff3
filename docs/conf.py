"""Sphinx configuration of the hqts documentation.

Built by ``.ci/run`` with ``sphinx-build -W --keep-going -b html docs docs/_build/html``:
warnings are errors, and every tutorial notebook (``tutorials/*.md``, myst-nb text
notebooks) is executed, so a tutorial whose command breaks fails the build.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent

# The package of this checkout, for autodoc and for the notebooks' kernels and `hqts`
# commands (they inherit the environment), whatever is installed elsewhere.
sys.path.insert(0, str(ROOT))
# docs/_scripts holds the tutorials' `%%bash` magic (docs_bash.py).
os.environ["PYTHONPATH"] = os.pathsep.join(
    p for p in (str(ROOT), str(DOCS / "_scripts"), os.environ.get("PYTHONPATH", "")) if p
)
# The `hqts` console script of the interpreter that builds the docs.
os.environ["PATH"] = os.pathsep.join((str(Path(sys.executable).parent), os.environ["PATH"]))
# The summary lines of `hqts` wrap at the console's width; outside a terminal that is 80.
os.environ.setdefault("COLUMNS", "100")
# Tutorials run without a D-Wave token, whatever the builder's machine holds.
os.environ.pop("DWAVE_API_TOKEN", None)

# Files a tutorial makes for the site (the benchmark tutorial's HTML report): copied into
# the built site as they are.
EXTRA = DOCS / "_generated" / "extra"
EXTRA.mkdir(parents=True, exist_ok=True)
os.environ["HQTS_DOCS_EXTRA"] = str(EXTRA)

sys.path.insert(0, str(DOCS / "_scripts"))
import bench_tables  # noqa: E402

# The benchmark tables are computed from the committed CSVs at every build, not typed.
bench_tables.write_all(ROOT / "benchmarks" / "results", DOCS / "_generated")

project = "hqts"
author = "the hqts developers"
copyright = "2026, the hqts developers"
release = version = "0.1.0"

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinxarg.ext",
]

templates_path = ["_templates"]
exclude_patterns = ["_build", "_generated", "jupyter_execute", "**.ipynb_checkpoints"]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb"}

# --- MyST and the notebooks -------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
nb_execution_mode = "force"  # every build runs every tutorial
nb_execution_raise_on_error = True  # a failing cell fails the build
nb_execution_timeout = 240  # seconds per cell; the first cell may compile the kernels
nb_execution_show_tb = True

# --- API reference ------------------------------------------------------------------------
autosummary_generate = True
autodoc_typehints = "none"  # numpydoc's Parameters sections carry the types
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# --- HTML ---------------------------------------------------------------------------------
html_theme = "furo"
html_title = "hqts"
html_static_path: list[str] = []
html_extra_path = ["_generated/extra"]
