"""Output locations checked before any work starts.

A command that writes a folder (``--out DIR``) or a file (``--out FILE.png``, ``--video
FILE.mp4``) calls :func:`check_output_dir` or :func:`check_output_file` after its other inputs
are checked and before it simulates anything, so a trial is never run only to lose its record.
Neither creates what it checks: writability is probed with a temporary entry that is removed
at once. An existing folder is accepted (runs resume into it).

Both raise :class:`~youbotsim.errors.ConfigError` naming the flag and the path, in one line.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from youbotsim.errors import ConfigError


def check_output_dir(path: str | os.PathLike[str], flag: str = "--out") -> Path:
    """``path`` is an existing writable folder, or one that can be created.

    Args:
        path: the output folder.
        flag: the command-line flag that named it (for the message).

    Returns:
        ``path`` as a :class:`~pathlib.Path`.

    Raises:
        ConfigError: it is an existing file, lies under a file, or cannot be written.
    """
    p = _as_path(path, flag)
    text = str(path)
    kind = _kind(p, flag, text)
    if kind is not None:
        if kind != "dir":
            raise ConfigError(flag, text, "is an existing file, not a folder; give a folder (new or existing)")
        _probe(p, flag, text, "the folder is not writable")
        return p
    parent = _existing_ancestor(p, flag, text)
    _probe(parent, flag, text, f"cannot create the folder: {str(parent)!r} is not writable")
    return p


def check_output_file(
    path: str | os.PathLike[str], flag: str = "--out", suffix: str | None = None
) -> Path:
    """``path`` can be written as a file: not a folder, its folder existing-and-writable or creatable.

    Args:
        path: the output file.
        flag: the command-line flag that named it.
        suffix: required file-name ending (e.g. ``".png"``), case-insensitive, or ``None``.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.

    Raises:
        ConfigError: wrong suffix, an existing folder, or an unwritable place.
    """
    p = _as_path(path, flag)
    text = str(path)
    kind = _kind(p, flag, text)
    if kind == "dir":
        hint = f"; give a file name ending in {suffix}" if suffix else "; give a file name"
        raise ConfigError(flag, text, f"is an existing folder, not a file{hint}")
    if suffix is not None and not p.name.lower().endswith(suffix.lower()):
        raise ConfigError(flag, text, f"must name a {suffix} file")
    if kind == "other":
        raise ConfigError(flag, text, "exists and is not a regular file")
    if kind == "file" and not os.access(p, os.W_OK):
        raise ConfigError(flag, text, "the file exists and is not writable")
    ancestor = _existing_ancestor(p.parent, flag, text)
    _probe(ancestor, flag, text, f"the folder {str(ancestor)!r} is not writable")
    return p


def _as_path(path: str | os.PathLike[str], flag: str) -> Path:
    """``path`` as a Path, refusing an empty name or a NUL byte."""
    text = os.fspath(path)
    if not str(text).strip():
        raise ConfigError(flag, str(text), "is empty; give a path")
    if "\x00" in str(text):
        raise ConfigError(flag, str(text).replace("\x00", "\\0"), "contains a NUL byte")
    return Path(text)


def _kind(p: Path, flag: str, text: str) -> str | None:
    """``"dir"``, ``"file"`` (regular), ``"other"`` (device, FIFO, socket) or ``None`` (absent)."""
    try:
        st = p.stat()
    except (FileNotFoundError, NotADirectoryError):
        return None
    except OSError as exc:  # a name too long, a symlink loop, no permission to look
        raise ConfigError(flag, text, f"is not a usable path ({exc.strerror or exc})") from None
    if stat.S_ISDIR(st.st_mode):
        return "dir"
    return "file" if stat.S_ISREG(st.st_mode) else "other"


def _existing_ancestor(p: Path, flag: str, text: str) -> Path:
    """The nearest existing ancestor of ``p`` (``p`` itself included), which must be a folder."""
    cur = p.absolute()
    while _kind(cur, flag, text) is None:
        if cur.parent == cur:
            raise ConfigError(flag, text, "no part of the path exists")
        cur = cur.parent
    if _kind(cur, flag, text) != "dir":
        raise ConfigError(flag, text, f"{str(cur)!r} is a file, so nothing can be created under it")
    return cur


def _probe(folder: Path, flag: str, text: str, message: str) -> None:
    """Create and remove a temporary folder in ``folder``: the only sure test of writability
    (``os.access`` says yes for root even where the file system refuses, e.g. under /proc)."""
    try:
        probe = tempfile.mkdtemp(prefix=".youbotsim-probe-", dir=folder)
    except OSError as exc:
        raise ConfigError(flag, text, f"{message} ({exc.strerror or exc})") from None
    try:
        os.rmdir(probe)
    except OSError:
        pass


#: the size of a progress bar's terminal where the terminal reports none [columns, lines]
BAR_FALLBACK_SIZE = (80, 20)


def bar_width() -> dict[str, object]:
    """tqdm's size arguments for a bar on stderr: the terminal's width as it changes, or
    :data:`BAR_FALLBACK_SIZE` where the terminal reports 0 columns or lines (a pseudo-terminal
    that ``script`` or a CI runner opens without a size), on which tqdm draws nothing at all."""
    import sys

    try:
        size = os.get_terminal_size(sys.stderr.fileno())
    except (OSError, ValueError, AttributeError):
        return {"dynamic_ncols": True}
    if size.columns > 0 and size.lines > 0:
        return {"dynamic_ncols": True}
    return {"ncols": size.columns or BAR_FALLBACK_SIZE[0], "nrows": size.lines or BAR_FALLBACK_SIZE[1]}
