import os
import shutil
import subprocess

import pytest


@pytest.fixture(scope="session")
def canopy_exe():
    """The `canopy` CLI of the same build (CTest sets CANOPY_EXE)."""
    exe = os.environ.get("CANOPY_EXE") or shutil.which("canopy")
    if not exe:
        pytest.fail("CANOPY_EXE is not set (run through ctest, or set it to build/.../canopy)")
    return exe


def run_cli(exe, *args):
    return subprocess.run([exe, *args], capture_output=True, text=True, check=False)
