"""Versions of installed distributions, as :func:`importlib.metadata.version` gives them,
without importing :mod:`importlib.metadata`.

A log records the versions of the libraries that made it. ``importlib.metadata`` imports the
``email`` package to parse a distribution's ``METADATA`` headers: about 50 ms of CPU, an
eighth of a ``verify simulate --log`` run. The same answer is read here the way
``importlib.metadata`` finds it - the first ``NAME-VERSION.dist-info`` folder of the
distribution along ``sys.path`` - taking the ``Version:`` header of its ``METADATA``; anything
else (an ``.egg-info``, a folder without that header) is left to ``importlib.metadata``.
"""

from __future__ import annotations

import os
import re
import sys


class PackageNotFoundError(ModuleNotFoundError):
    """No distribution of that name is installed (``importlib.metadata``'s meaning)."""


def _normal(name: str) -> str:
    # PEP 503 normalisation; installers write dist-info names with '_' for the separators
    return re.sub(r"[-_.]+", "_", name).lower()


def version(name: str) -> str:
    """Version of the installed distribution ``name``; raises :class:`PackageNotFoundError`
    when there is none."""
    want = _normal(name)
    for entry in sys.path:
        try:
            names = os.listdir(entry or ".")
        except OSError:
            continue
        for folder in names:
            stem, dot, kind = folder.rpartition(".")
            if kind not in ("dist-info", "egg-info") or \
                    _normal(stem.partition("-")[0]) != want:
                continue
            found = _header(os.path.join(entry or ".", folder)) if kind == "dist-info" else None
            return found if found is not None else _metadata_version(name)
    return _metadata_version(name)


def _header(folder: str) -> str | None:
    try:
        with open(os.path.join(folder, "METADATA"), encoding="utf-8") as f:
            for line in f:
                if not line.strip():
                    return None          # end of the headers
                if line.startswith("Version:"):
                    return line[len("Version:"):].strip()
    except OSError:
        return None
    return None


def _metadata_version(name: str) -> str:
    from importlib import metadata

    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        raise PackageNotFoundError(name) from None
