"""The Blender tests: skipped unless KEYPOSES_BLENDER_PYTHON names a Python with ``bpy``.

``bash blender/make_venv.sh`` makes that environment (.venv-blender/: bpy 4.5 from PyPI,
whose numpy < 2 pin conflicts with the main environment); ``.ci/run`` sets the variable.
"""

import gzip
import shutil
import sys
from pathlib import Path

import pytest

# in_blender.py imports bpy: it runs only in the Blender environment, never collected here.
collect_ignore = ["in_blender.py"]

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # blender_env
SAMPLE = HERE.parents[1] / "src" / "keyposes" / "data" / "cmu_01_01_jumps.bvh.gz"  # "jumps"


@pytest.fixture(scope="session")
def jumps_bvh(tmp_path_factory):
    """The bundled CMU clip as a plain .bvh (Blender's importer does not read .gz)."""
    path = tmp_path_factory.mktemp("take") / "jumps.bvh"
    with gzip.open(SAMPLE) as gz, open(path, "wb") as dst:
        shutil.copyfileobj(gz, dst)
    return path


