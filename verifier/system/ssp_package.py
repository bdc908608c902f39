"""Safe access to the files of an SSP 1.0 package (a ``.ssp`` zip or a folder).

Hostile packages are refused before anything is written: an entry name that is absolute or
has a ``..`` component, a symbolic link, a member beyond the size bounds; files are copied
only to new files inside the extraction folder.
"""

from __future__ import annotations

import os
import posixpath
import re
import shutil
import zipfile
import zlib
from pathlib import Path

from ..errors import InputError

# Bounds on what a package may make the tool read or write: the description files are parsed
# in memory, an FMU is copied to disk; beyond these a file is refused, not read.
MAX_XML_BYTES = 64 * 2**20
MAX_MEMBER_BYTES = 2**30
_S_IFMT, _S_IFLNK = 0o170000, 0o120000


def unsafe_member_reason(name: str) -> str | None:
    """Why a package entry name could resolve outside the package folder, or None.

    Refused: absolute names (``/x``, ``C:x``, ``\\x``), a ``..`` or empty component, a
    backslash (a separator on Windows) and NUL. Checked on the name itself, not after
    normalisation, so ``a/../b`` is refused as well: no valid package needs it.
    """
    if not name:
        return "empty name"
    if "\0" in name:
        return "NUL in the name"
    if "\\" in name:
        return "backslash in the name"
    if name.startswith("/") or re.match(r"^[A-Za-z]:", name):
        return "absolute name"
    parts = name.rstrip("/").split("/")
    if any(part in ("..", ".", "") for part in parts):
        return "'..', '.' or empty path component"
    return None


def unsafe_component_name_reason(name: str) -> str | None:
    """Why a component name cannot name a folder of its own (it is used as one), or None."""
    if name in ("", ".", ".."):
        return "not a plain name"
    for bad, what in (("/", "'/'"), ("\\", "a backslash"), ("\0", "NUL")):
        if bad in name:
            return f"contains {what}"
    return None


class SspPackage:
    """Access to the files of a zip or a directory package.

    Every entry is checked when the package is opened, before anything is read or written:
    a name that could resolve outside the package, a symbolic link (a zip entry with the
    link mode, or a link anywhere in a directory package) or a member beyond the size
    bounds makes the whole package refused.
    """

    def __init__(self, path: Path):
        self.path = path
        self._zip = None
        if path.is_dir():
            self._names = self._scan_dir()
            return
        if not path.is_file():
            raise InputError("not a regular file (an SSP is a zip file or a folder)",
                             file=str(path))
        try:
            self._zip = zipfile.ZipFile(path)
        except (zipfile.BadZipFile, OSError) as exc:
            msg = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
            raise InputError(f"not an SSP package (zip): {msg}", file=str(path)) from None
        self._names = set()
        for info in self._zip.infolist():
            reason = unsafe_member_reason(info.filename)
            if reason is None and (info.external_attr >> 16) & _S_IFMT == _S_IFLNK:
                reason = "symbolic link"
            if reason is None and info.file_size > MAX_MEMBER_BYTES:
                reason = f"larger than {MAX_MEMBER_BYTES} bytes"
            if reason is not None:
                self._zip.close()
                raise InputError(f"package entry {info.filename!r} refused: {reason}",
                                 file=str(path))
            if not info.is_dir():
                self._names.add(info.filename)

    def _scan_dir(self) -> set[str]:
        names = set()
        for top, dirs, files in os.walk(self.path, followlinks=False):
            for entry in dirs + files:
                full = Path(top) / entry
                if full.is_symlink():
                    raise InputError(f"package entry "
                                     f"'{full.relative_to(self.path).as_posix()}' refused: "
                                     "symbolic link", file=str(self.path))
            for entry in files:
                names.add((Path(top) / entry).relative_to(self.path).as_posix())
        return names

    def names(self) -> set[str]:
        """The names of the package's entries."""
        return set(self._names)

    @property
    def is_zip(self) -> bool:
        return self._zip is not None

    def open(self, name: str):
        """A binary file object of member ``name`` of a zip package (the caller checks it is
        one of :meth:`names`)."""
        return self._zip.open(name)

    def read(self, name: str, file: str | None = None) -> bytes:
        """Bytes of a description file of the package, at most MAX_XML_BYTES."""
        if name not in self._names:
            raise InputError(f"no file '{name}' in the package", file=file or str(self.path))
        size = (self._zip.getinfo(name).file_size if self._zip is not None
                else (self.path / name).stat().st_size)
        if size > MAX_XML_BYTES:
            raise InputError(f"'{name}' is larger than {MAX_XML_BYTES} bytes",
                             file=file or str(self.path))
        if self._zip is not None:
            try:
                return self._zip.read(name)
            except (zipfile.BadZipFile, OSError, EOFError, zlib.error) as exc:
                raise InputError(f"'{name}': corrupt package entry: {exc}",
                                 file=str(self.path)) from None
        return (self.path / name).read_bytes()

    def extract(self, name: str, out_dir: Path) -> Path:
        """Copy member ``name`` to ``out_dir/<basename>`` and return that path.

        The target must lie inside ``out_dir`` once resolved, and is created new
        (``O_EXCL``, ``O_NOFOLLOW``): an existing file or a link there is never written
        through.
        """
        if self._zip is None:
            return self.path / name
        out_dir.mkdir(parents=True, exist_ok=True)
        target = out_dir / posixpath.basename(name)
        root = out_dir.resolve()
        if target.resolve().parent != root:
            raise InputError(f"package entry '{name}' refused: resolves outside "
                             f"{out_dir}", file=str(self.path))
        flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
        try:
            fd = os.open(target, flags, 0o644)
        except OSError as exc:
            raise InputError(f"cannot extract '{name}' to {target}: {exc.strerror}",
                             file=str(self.path)) from None
        try:
            with os.fdopen(fd, "wb") as out, self._zip.open(name) as src:
                shutil.copyfileobj(src, out, 2**20)
        except (zipfile.BadZipFile, EOFError, zlib.error) as exc:
            raise InputError(f"'{name}': corrupt package entry: {exc}",
                             file=str(self.path)) from None
        except OSError as exc:
            raise InputError(f"cannot extract '{name}' to {target}: {exc.strerror}",
                             file=str(self.path)) from None
        return target

    def close(self):
        """Closes the package's zip file, if open."""
        if self._zip is not None:
            self._zip.close()


def resolve_member(pkg_names: set[str], source: str) -> str | None:
    """Package-relative path of a ``source`` URI (relative reference), or None if absent."""
    if source.startswith("file:") or "://" in source:
        return None
    name = posixpath.normpath(source)
    if unsafe_member_reason(name) is not None:
        return None
    return name if name in pkg_names else None
