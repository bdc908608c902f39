"""MCAP logs of co-simulation runs: a streaming writer and a reader returning numpy arrays.

See :mod:`verifier.log.writer` for the encoding (JSON messages with a JSON Schema per
component channel) and why it was chosen.
"""

from .data import Event, LogData, Signal
from .reader import read_log
from .writer import Channel, Field, LogWriter, component_schema

__all__ = ["Event", "LogData", "Signal", "read_log", "LogWriter", "Field", "Channel",
           "component_schema"]
