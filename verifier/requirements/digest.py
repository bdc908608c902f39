"""Digests of run logs for the reports.

The logger keeps everything that depends on the wall clock in one MCAP metadata record
named ``wallclock`` (fixed width, so no offset elsewhere in the file moves): two runs with
the same inputs and seed give files that differ only inside that record. The SHA-256 of the
whole file therefore changes on every rerun, and a report that carried it could never be
byte-identical to its rerun. The reports carry instead

* :func:`log_content_sha256`, "SHA-256 of the log without its wall-clock record": the
  SHA-256 of the file's bytes with the ``wallclock`` metadata record left out (opcode,
  length and body) and the data-section CRC of the ``DataEnd`` record, which would cover
  that record, hashed as zero. Equal for reruns; any other changed byte changes it. A file
  that is not MCAP (a CSV log) has no such record: its digest is the whole file's SHA-256.

The SHA-256 of each whole log file (:func:`sha256_of`) is written next to the logs, in
``runs/SHA256SUMS`` (``sha256sum -c`` format), where a value that changes each rerun is
expected; a log given with ``--log`` is an input, so its file SHA-256 is in the reports too.
"""

from __future__ import annotations

import hashlib
import struct
from pathlib import Path

from ..master.fmu import sha256

_MAGIC = b"\x89MCAP0\r\n"
_HEAD = struct.Struct("<BQ")
_OP_DATA_END, _OP_METADATA = 0x0F, 0x0C
#: the logger's wall-clock metadata record (verifier.log.writer.META_WALLCLOCK)
WALLCLOCK = b"wallclock"


#: SHA-256 of the whole file (the master's, which also hashes the FMUs and the SSP)
sha256_of = sha256


def log_content_sha256(path: str | Path) -> str:
    """SHA-256 of the log without its ``wallclock`` record (see the module docstring)."""
    data = Path(path).read_bytes()
    if not data.startswith(_MAGIC):
        return hashlib.sha256(data).hexdigest()
    h = hashlib.sha256(_MAGIC)
    pos, total = len(_MAGIC), len(data)
    while pos + _HEAD.size <= total:
        opcode, length = _HEAD.unpack_from(data, pos)
        end = pos + _HEAD.size + length
        if end > total:
            break   # truncated: the rest is hashed as it is
        body = data[pos + _HEAD.size:end]
        if opcode == _OP_METADATA and _metadata_name(body) == WALLCLOCK:
            pos = end
            continue
        if opcode == _OP_DATA_END and length >= 4:
            h.update(data[pos:pos + _HEAD.size] + b"\0\0\0\0" + body[4:])
        else:
            h.update(data[pos:end])
        pos = end
        if opcode == 0x02:   # footer: the closing magic follows
            break
    h.update(data[pos:])
    return h.hexdigest()


def _metadata_name(body: bytes) -> bytes | None:
    if len(body) < 4:
        return None
    (n,) = struct.unpack_from("<I", body, 0)
    return body[4:4 + n]


def write_sha256sums(runs_dir: str | Path, logs: list[str | Path]) -> Path | None:
    """``runs_dir/SHA256SUMS``: the whole-file SHA-256 of each log (names relative to
    ``runs_dir``), sorted by name; None if there are no logs."""
    runs_dir = Path(runs_dir)
    rows = sorted({Path(p).name: sha256_of(p) for p in logs if Path(p).is_file()}.items())
    if not rows:
        return None
    path = runs_dir / "SHA256SUMS"
    path.write_text("".join(f"{digest}  {name}\n" for name, digest in rows), encoding="utf-8")
    return path
