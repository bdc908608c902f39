"""A small C library of the tool's own (the stepping kernel, the log's record fill) compiled at
first use by the project's compiler driver and cached by its source hash.

One place for the rule: the library lives in ``<cache>/<folder>-<key>/`` where ``<key>`` is the
SHA-256 of the source, the compiler command and the flags, so a changed source, compiler or
flag builds a new one; it is built in a temporary folder and renamed into place, so concurrent
processes never load a half-written file.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from pathlib import Path

from ..cachedir import cache_root


def library_key(source: Path, compiler: list[str]) -> str:
    """The cache key of ``source`` built by ``compiler`` (argv prefix with extra flags)."""
    from .compiler import CFLAGS

    h = hashlib.sha256(source.read_bytes())
    h.update(b"\0" + " ".join([shutil.which(compiler[0]) or compiler[0], *compiler[1:]])
             .encode())
    h.update(b"\0" + " ".join(CFLAGS).encode())
    return h.hexdigest()[:16]


def cached_library(source: Path, folder: str, stem: str, extra_flags=()) -> Path:
    """The shared library ``stem`` built from ``source`` (a C file) with ``extra_flags`` for
    this machine, in ``<cache>/<folder>-<key>/``, compiled first if it is not there."""
    from ..errors import ToolError
    from .compiler import compile_shared_library, find_compiler, platform_folder

    compiler = [*find_compiler(), *extra_flags]
    where = cache_root() / f"{folder}-{library_key(source, compiler)}"
    lib = where / f"{stem}{platform_folder()[1]}"
    if lib.is_file():
        return lib
    try:
        where.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".build-", dir=where))
    except OSError as exc:
        raise ToolError(f"cannot create the cache folder {where}: {exc.strerror}") from None
    try:
        src = tmp / "src"
        src.mkdir()
        shutil.copyfile(source, src / source.name)
        built, _ = compile_shared_library(src, [source.name], lib.name, compiler)
        os.replace(built, lib)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return lib
