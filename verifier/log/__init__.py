"""MCAP logs of co-simulation runs: a streaming writer and a reader returning numpy arrays.

See :mod:`verifier.log.writer` for the encoding (fixed-layout protobuf messages with their
FileDescriptorSet, one channel per component) and why it was chosen; the reader also reads
the JSON logs of earlier versions.
"""

from .data import Event, LogData, Signal
from .reader import read_log
from .writer import Channel, Field, LogWriter

__all__ = ["Event", "LogData", "Signal", "read_log", "LogWriter", "Field", "Channel"]
