"""Shared fixtures of the Python tests (run by ctest: python.<file>): the built CLI and the
source tree, from the environment ctest sets (tests/CMakeLists.txt)."""

import os
import pathlib

import pytest


@pytest.fixture(scope="session")
def cli():
    """The built impactkit executable (to compare the module with, in tests only)."""
    return os.environ["IMPACTKIT_CLI"]


@pytest.fixture(scope="session")
def source_dir():
    return pathlib.Path(os.environ["IMPACTKIT_SOURCE_DIR"])
