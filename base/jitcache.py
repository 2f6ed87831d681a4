"""Keep numba's on-disk cache honest.

numba keys a cached kernel to its own source file only, yet compiled functions here call compiled
functions of other files (the kernel compiles in the laws of porosity.py, copper.py, ...). A
package calls :func:`refresh` on import with every source its kernels compile in: when any of them
changed, the package's cached kernels are dropped and numba compiles afresh.
"""
import hashlib
from pathlib import Path


def refresh(package_dir, sources):
    """Drop ``package_dir/__pycache__/*.nbi|*.nbc`` unless ``sources`` (paths) are unchanged since
    the last call (a SHA-256 stamp beside them)."""
    cache = Path(package_dir) / "__pycache__"
    digest = hashlib.sha256(b"".join(Path(p).read_bytes() for p in sources if Path(p).exists())).hexdigest()
    stamp = cache / "numba-sources.sha256"
    try:
        if stamp.exists() and stamp.read_text() == digest:
            return
        for f in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
            f.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # read-only install: numba then recompiles in memory
        pass
