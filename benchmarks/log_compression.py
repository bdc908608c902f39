"""The log's chunk compression against the other MCAP compressions, on a log's own records
(part of ``bench_master.py``'s report, not a test)."""

from __future__ import annotations

import statistics
import time


def compression_table(log: str, steps: int, repeat: int) -> None:
    """CPU per step and compression ratio of each MCAP chunk compression on the records of
    the logged run's chunks (the log's own records, decompressed), median of ``repeat``
    alternating rounds: what the log's lz4 trades against zstd and against none."""
    import zlib

    import lz4.frame
    import zstandard
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    chunks = []
    with open(log, "rb") as f:
        for r in StreamReader(f, emit_chunks=True).records:
            if isinstance(r, Chunk):
                chunks.append(lz4.frame.decompress(r.data) if r.compression == "lz4" else
                              zstandard.ZstdDecompressor().decompress(
                                  r.data, max_output_size=r.uncompressed_size)
                              if r.compression == "zstd" else r.data)
    total = sum(map(len, chunks))
    ways = {"lz4 (the log's)": lz4.frame.compress,
            "zstd level 1": zstandard.ZstdCompressor(level=1).compress,
            "zstd level -3": zstandard.ZstdCompressor(level=-3).compress,
            "CRC-32 of the records (every chunk)": lambda d: zlib.crc32(d).to_bytes(4, "little")}
    cpu: dict[str, list[float]] = {k: [] for k in ways}
    size = {}
    for i in range(repeat):
        for name, fn in (list(ways.items())[::-1] if i % 2 else ways.items()):
            c0 = time.process_time()
            size[name] = sum(len(fn(c)) for c in chunks)
            cpu[name].append(time.process_time() - c0)
    print(f"chunk compression of the log's {len(chunks)} chunks ({total / 2 ** 20:.2f} MiB of "
          f"records), in this process, median of {repeat}")
    print("| compression | compressed MiB | ratio | CPU per 1 ms step |\n|---|---|---|---|")
    for name in ways:
        ratio = f"{total / size[name]:.2f}" if size[name] > 4 * len(chunks) else "-"
        mib = f"{size[name] / 2 ** 20:.2f}" if ratio != "-" else "-"
        print(f"| {name} | {mib} | {ratio} | {1e6 * statistics.median(cpu[name]) / steps:.2f}"
              " us |")
    print()
