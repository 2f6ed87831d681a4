"""A package of another git revision, imported beside this tree's, for a benchmark that times both
in one process (``bench_lumped.py``, ``bench_fem.py``)."""
import importlib
import subprocess
import sys
import tarfile
import tempfile
from io import BytesIO
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def baseline_package(rev, package):
    """Import ``package/`` (``"lumped"``, ``"fem"``) of git revision ``rev`` as ``<package>_base``
    (extracted by ``git archive`` into a temporary directory put on ``sys.path``): a revision whose
    package stands alone, or imports only what this tree also provides."""
    data = subprocess.run(["git", "archive", rev, package], cwd=ROOT, capture_output=True, check=True).stdout
    tmp = Path(tempfile.mkdtemp(prefix=f"{package}_base_"))
    with tarfile.open(fileobj=BytesIO(data)) as tar:
        tar.extractall(tmp, filter="data")
    (tmp / package).rename(tmp / f"{package}_base")
    sys.path.insert(0, str(tmp))
    return importlib.import_module(f"{package}_base")
