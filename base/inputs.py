"""Reading the small text files a command takes as input (scenes, sweep specs, scheduler files):
bounded, so that a path that is not a text file of reasonable size (``/dev/zero``, a device, a
multi-gigabyte file given by mistake) is refused with one line instead of exhausting memory.
Pipes (``<(...)``, ``/dev/stdin``) are read as files are, up to the same bound."""
from pathlib import Path

from .errors import InputError

#: Largest input text file read (bytes): a scene with a measured compaction curve of ten thousand
#: points is some 300 kB.
MAX_INPUT_BYTES = 16 * 2 ** 20


def read_bounded(path, limit):
    """At most ``limit + 1`` bytes of ``path``, read in chunks (a buffer of ``limit`` bytes is
    never allocated for a small file)."""
    chunks, size = [], 0
    with open(path, "rb") as f:
        while size <= limit:
            chunk = f.read(min(1 << 16, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    return b"".join(chunks)


def read_text(path, what, error=InputError, limit=MAX_INPUT_BYTES):
    """The text of file ``path`` (UTF-8), refused (``error`` naming ``what`` and the path) if it
    cannot be read, is a directory, is not UTF-8 text or is longer than ``limit`` bytes."""
    path = Path(path)
    try:
        data = read_bounded(path, limit)
    except IsADirectoryError:
        raise error(f"cannot read {what} '{path}': it is a directory") from None
    except OSError as err:
        raise error(f"cannot read {what} '{path}': {err.strerror or err}") from None
    if len(data) > limit:
        raise error(f"{what} '{path}' is larger than {limit / 2 ** 20:g} MiB: not a {what} (a device or a "
                    f"data file given by mistake?)")
    if b"\0" in data:
        raise error(f"{what} '{path}' is not a text file (it holds NUL bytes)")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise error(f"{what} '{path}' is not UTF-8 text: {err}") from None
