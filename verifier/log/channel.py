"""One component's channel in the log: the fixed byte layout of its Message records
(:mod:`verifier.log.protobuf` for the payload), and one message written at a time."""

from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING

from .protobuf import payload_layout

if TYPE_CHECKING:
    from .writer import Field, LogWriter


class Channel:
    """One component's channel: the fixed byte layout of its Message records.

    ``fields`` must be ordered Reals first, then Integers, then Booleans (the master's
    buffers). :meth:`write` adds one message; the master uses :meth:`LogWriter.write_chunk`.
    """

    def __init__(self, writer: "LogWriter", channel_id: int, fields: list[Field]):
        self._writer = writer
        self.id = channel_id
        self.fields = fields
        order = {"Real": 0, "Integer": 1, "Boolean": 2}
        if [order[f.type] for f in fields] != sorted(order[f.type] for f in fields):
            raise ValueError("fields must be ordered Real, Integer, Boolean")
        self.n_real = sum(f.type == "Real" for f in fields)
        self.n_int = sum(f.type == "Integer" for f in fields)
        self.n_bool = sum(f.type == "Boolean" for f in fields)
        from .mcap_file import MESSAGE_HEADER_SIZE, message_record
        formats, self.payload_offsets, payload = payload_layout([f.type for f in fields])
        self._formats = formats
        self.record_size = MESSAGE_HEADER_SIZE + len(payload)
        #: the channel's Message record with zero sequence, times and values
        self.template = message_record(channel_id, 0, 0, payload)

    @cached_property
    def dtype(self):
        """The Message record as a NumPy structured dtype (``head``, ``msg``)."""
        import numpy as np

        from .mcap_file import message_header_dtype
        head = message_header_dtype()
        payload = np.dtype({"names": ["t", *(f"v{i}" for i in range(len(self.fields)))],
                            "formats": self._formats, "offsets": self.payload_offsets,
                            "itemsize": self.record_size - head.itemsize})
        return np.dtype({"names": ["head", "msg"], "formats": [head, payload],
                         "offsets": [0, head.itemsize], "itemsize": self.record_size})

    def fill(self, rec, ks, t, ns, reals, ints, bools) -> None:
        """Write the variable parts of records ``rec`` (a structured array of
        :attr:`dtype`): points ``ks`` at times ``t`` (``ns``), value columns."""
        h = rec["head"]
        h["sequence"] = ks
        h["log_time"] = ns          # stamps: time zero + t (LogWriter.stamp)
        h["publish_time"] = ns
        m = rec["msg"]
        m["t"] = t
        i = 0
        for cols, n in ((reals, self.n_real), (ints, self.n_int)):
            for j in range(n):
                m[f"v{i}"] = cols[:, j]
                i += 1
        for j in range(self.n_bool):
            m[f"v{i}"] = bools[:, j] != 0
            i += 1

    def write(self, t: float, reals, ints=(), bools=()) -> None:
        """One message at time ``t`` [s] (a value sequence per type)."""
        import numpy as np

        rec = np.frombuffer(bytearray(self.template), dtype=self.dtype)
        ns = self._writer.stamp(t)
        k = self._writer._next_sequence(self.id)
        self.fill(rec, [k], [t], [ns], np.array([reals], dtype=np.float64).reshape(1, -1),
                  np.array([ints], dtype=np.int32).reshape(1, -1),
                  np.array([bools], dtype=np.int32).reshape(1, -1))
        self._writer._add_pending(self.id, ns, rec.tobytes())
