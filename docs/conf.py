"""Sphinx configuration of the uav-mpc documentation (MyST Markdown pages, `make docs`)."""

import importlib.util
import os
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))

project = "uav-mpc"
author = "uav-mpc developers"
copyright = "uav-mpc developers, MIT licence"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinxarg.ext",
    "sphinxcontrib.mermaid",
    "uavmpc_docs",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_fence_as_directive = ["mermaid"]  # the README's node graph renders on GitHub and here
myst_heading_anchors = 3
exclude_patterns = ["_build", "_generated", "README.md"]

# API reference: numpy-style docstrings, members in source order, type hints in the signature.
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_ivar = True  # an Attributes entry may also be a documented property
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_preserve_defaults = True

html_theme = "alabaster"
html_title = "uav-mpc"
html_static_path: list[str] = []
autosummary_generate = True
autosummary_imported_members = False
templates_path = ["_templates"]

# The pages that start ROS nodes (parameters, tutorials) run on a domain of their own: the one
# the environment names (the test suite's), else one held for this build as tests hold theirs.
if "ROS_DOMAIN_ID" not in os.environ:
    _path = ROOT / "tests" / "ros" / "domains.py"
    _spec = importlib.util.spec_from_file_location("domains", _path)
    _domains = importlib.util.module_from_spec(_spec)
    _spec.loader.exec_module(_domains)
    _held = _domains.held_domain()
    os.environ["ROS_DOMAIN_ID"] = str(_held.__enter__())
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

# The tutorials write their outputs here (git-ignored), fresh for every build.
shutil.rmtree(ROOT / "docs" / "_generated", ignore_errors=True)
(ROOT / "docs" / "_generated").mkdir()
# A short name in a docstring that several classes define (``position``) is not an error.
suppress_warnings = ["ref.python"]
# The API pages are generated afresh: a module renamed or moved leaves no stale page behind.
shutil.rmtree(ROOT / "docs" / "reference" / "_api", ignore_errors=True)
