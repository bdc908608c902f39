"""Fixed-layout protobuf messages of a component's channel, encoded and decoded in bulk.

One message per communication point: field 1 ``double t`` [s], then one field per logged
variable in the channel's order - ``double`` for a Real, ``sfixed32`` for an Integer (FMI
Integers are 32-bit), ``bool`` for a Boolean. Every field is always written, even when it
holds its default value (protobuf parsers accept explicit defaults), and each has a fixed
width (double: tag + 8 bytes, sfixed32: tag + 4, bool: tag + 1 byte 0 or 1), so every
message of a channel has the same byte layout: a chunk of messages is written without a
per-message call (:mod:`verifier.log.records_c`) and read back with one NumPy
``frombuffer``. Doubles are the IEEE bytes, so values (NaN, infinities and -0 included) are
bit-exact.

The schema is a ``FileDescriptorSet`` (MCAP schema encoding ``protobuf``, Foxglove's native
one), so Foxglove, the ``mcap`` CLI and ``mcap-protobuf-support`` decode the messages
without generated code. Protobuf field names must be identifiers: a variable name that is
not one is mapped (non-identifier characters to ``_``, a leading digit prefixed, repeats
numbered) and the channel's ``fields`` metadata keeps the FMU's own name next to its unit,
description and causality.
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

if TYPE_CHECKING:   # NumPy for the reader and the reference fill; a logged run does without
    import numpy as np

#: protobuf wire types
_I64, _I32, _VARINT = 1, 5, 0
#: FMI type -> (protobuf type name, FieldDescriptorProto type number, wire type, NumPy dtype)
PROTO_TYPES = {"Real": ("double", 1, _I64, "<f8"), "Integer": ("sfixed32", 15, _I32, "<i4"),
               "Boolean": ("bool", 8, _VARINT, "u1")}
#: bytes of each value on the wire (after its tag)
_WIDTH = {"<f8": 8, "<i4": 4, "u1": 1}
_TYPE_BY_NUMBER = {v[1]: k for k, v in PROTO_TYPES.items()}
#: FieldDescriptorProto.LABEL_OPTIONAL
_LABEL_OPTIONAL = 1
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def proto_names(names: list[str]) -> list[str]:
    """Protobuf field names for variable ``names`` (unchanged when they are identifiers)."""
    out, seen = [], {"t"}
    for name in names:
        p = name if _IDENT.match(name) else re.sub(r"[^A-Za-z0-9_]", "_", name)
        if not p or p[0].isdigit():
            p = "v_" + p
        base, i = p, 2
        while p in seen:
            p, i = f"{base}_{i}", i + 1
        seen.add(p)
        out.append(p)
    return out


def _varint(n: int) -> bytes:
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def payload_layout(types: list[str]) -> tuple[list[str], list[int], bytes]:
    """The byte layout of one message holding ``t`` then fields of FMI ``types``: each value's
    NumPy-style format (``t`` first) and byte offset, and the message's constant bytes (tags
    in place, values zero)."""
    formats, offsets = [], []
    template = bytearray()
    for i, ty in enumerate(["Real", *types]):
        _, _, wire, fmt = PROTO_TYPES[ty]
        template += _varint(((i + 1) << 3) | wire)
        formats.append(fmt)
        offsets.append(len(template))
        template += bytes(_WIDTH[fmt])
    return formats, offsets, bytes(template)


def payload_dtype(types: list[str]) -> tuple[np.dtype, bytes]:
    """Structured dtype of one message holding ``t`` then fields of FMI ``types``, and the
    message's constant bytes (tags in place, values zero). Value fields are ``v0``, ``v1``...
    (``t`` for the time)."""
    import numpy as np

    formats, offsets, template = payload_layout(types)
    names = ["t", *(f"v{i}" for i in range(len(types)))]
    dt = np.dtype({"names": names, "formats": formats, "offsets": offsets,
                   "itemsize": len(template)})
    return dt, template


def _field(number: int, value: int | str | bytes) -> bytes:
    """One protobuf field: a varint for an int, length-delimited for text and bytes."""
    if isinstance(value, int):
        return _varint(number << 3) + _varint(value)
    data = value.encode() if isinstance(value, str) else value
    return _varint(number << 3 | 2) + _varint(len(data)) + data


def file_descriptor_set(package: str, message: str, fields: list[tuple[str, str]]) -> bytes:
    """Serialised ``FileDescriptorSet`` of message ``package.message`` with ``t`` (field 1)
    and ``fields`` (protobuf name, FMI type) numbered from 2.

    Encoded here, field by field in number order as protobuf's deterministic serialisation
    writes it (descriptor.proto: FileDescriptorProto name 1, package 2, message_type 4,
    syntax 12; DescriptorProto name 1, field 2; FieldDescriptorProto name 1, number 3,
    label 4, type 5): importing ``google.protobuf.descriptor_pb2`` to build it cost about
    45 ms of CPU of every logged run. The tests compare it with descriptor_pb2's bytes."""
    msg = _field(1, message)
    for number, (name, ty) in enumerate([("t", "Real"), *fields], start=1):
        msg += _field(2, _field(1, name) + _field(3, number) + _field(4, _LABEL_OPTIONAL)
                      + _field(5, PROTO_TYPES[ty][1]))
    fd = (_field(1, f"{package}/{message}.proto") + _field(2, package) + _field(4, msg)
          + _field(12, "proto3"))
    return _field(1, fd)


def schema_fields(data: bytes, message: str) -> list[tuple[str, str, int]] | None:
    """(protobuf name, FMI type, field number) of message ``message`` (full name) in the
    serialised FileDescriptorSet ``data``, in field order; None if not found or not a type
    this module writes."""
    from google.protobuf import descriptor_pb2

    fds = descriptor_pb2.FileDescriptorSet.FromString(data)
    for fd in fds.file:
        for msg in fd.message_type:
            full = f"{fd.package}.{msg.name}" if fd.package else msg.name
            if full != message:
                continue
            out = []
            for f in msg.field:
                ty = _TYPE_BY_NUMBER.get(f.type)
                if ty is None:
                    return None
                out.append((f.name, ty, f.number))
            return out
    return None


def decode_fixed(blobs: list[bytes], types: list[str]) -> np.ndarray | None:
    """The messages ``blobs`` as one structured array (fields ``t``, ``v0``...) when every
    one has exactly the fixed layout of :func:`payload_dtype`, else None."""
    import numpy as np

    dt, template = payload_dtype(types)
    joined = b"".join(blobs)
    if len(joined) != len(blobs) * dt.itemsize:
        return None
    raw = np.frombuffer(joined, dtype=np.uint8).reshape(len(blobs), dt.itemsize)
    # the tag bytes (everything but the values) must equal the template's in every message
    mask = np.ones(dt.itemsize, dtype=bool)
    for name in dt.names:
        off = dt.fields[name][1]
        mask[off:off + dt.fields[name][0].itemsize] = False
    tmpl = np.frombuffer(template, dtype=np.uint8)
    if len(blobs) and not np.array_equal(raw[:, mask], np.broadcast_to(tmpl[mask],
                                                                       (len(blobs), mask.sum()))):
        return None
    arr = np.frombuffer(joined, dtype=dt)
    for i, ty in enumerate(types):
        if ty == "Boolean" and len(arr) and arr[f"v{i}"].max(initial=0) > 1:
            return None   # a bool varint > 1 byte would not fit; > 1 in one byte is invalid
    return arr
