"""MCAP logs of co-simulation runs: a streaming writer and a reader returning numpy arrays.

See :mod:`verifier.log.writer` for the encoding (fixed-layout protobuf messages with their
FileDescriptorSet, one channel per component) and why it was chosen; the reader also reads
the JSON logs of earlier versions.
"""

from .data import Event, LogData, Signal

__all__ = ["Event", "LogData", "Signal", "read_log", "LogWriter", "Field", "Channel"]

_LAZY = {"read_log": "reader", "LogWriter": "writer", "Field": "writer", "Channel": "channel"}


def __getattr__(name: str):
    # the reader and the writer (with the mcap package) load on first use: the master
    # imports verifier.log.data for every run, logged or not
    if name in _LAZY:
        from importlib import import_module
        return getattr(import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
