"""The one build setting pyproject.toml cannot state: the package list, found rather than written out.

``[tool.setuptools.packages.find]`` cannot be combined with the two data packages that
pyproject.toml maps from the top-level ``shaders/`` and ``assets/`` folders (``package-dir``), so
the list is made here: every package under ``viewer/`` (a folder with an ``__init__.py``), plus
those two.  Everything else (metadata, package-dir, package-data) is in pyproject.toml.
"""

from setuptools import find_packages, setup

DATA_PACKAGES = ["viewer._shaders", "viewer._assets"]   # [tool.setuptools.package-dir] in pyproject.toml

setup(packages=find_packages(include=["viewer", "viewer.*"]) + DATA_PACKAGES)
