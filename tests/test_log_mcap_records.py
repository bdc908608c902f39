"""The MCAP records the log writer serialises itself (``verifier.log.mcap_records``) against
the ``mcap`` package's serialisation of the same records, byte for byte, on random inputs:
text past one byte per character, empty and large maps, every integer field at its width's
limits."""

from __future__ import annotations

import random

from mcap.data_stream import RecordBuilder
from mcap.records import (Channel, ChunkIndex, DataEnd, Footer, Header, Metadata,
                          MetadataIndex, Schema, Statistics, SummaryOffset)

from verifier.log import mcap_records as rec

ALPHABET = "abcxyz_/.0129 ÄéΩ→🙂\x00"


def _mcap(record) -> bytes:
    b = RecordBuilder()
    record.write(b)
    return b.end()


def _text(rng) -> str:
    return "".join(rng.choice(ALPHABET) for _ in range(rng.choice([0, 1, 5, 40, 300])))


def _int(rng, bits: int) -> int:
    return rng.choice([0, 1, 2 ** bits - 1, rng.randrange(2 ** bits)])


def _map(rng) -> dict[str, str]:
    return {_text(rng) + str(i): _text(rng) for i in range(rng.choice([0, 1, 3, 50]))}


def test_records_equal_the_mcap_packages():
    rng = random.Random(11)
    for _ in range(200):
        profile, library, name, enc = _text(rng), _text(rng), _text(rng), _text(rng)
        data = bytes(rng.randrange(256) for _ in range(rng.choice([0, 1, 100, 5000])))
        i16, i32, i64 = _int(rng, 16), _int(rng, 32), _int(rng, 64)
        meta = _map(rng)
        counts = {_int(rng, 16): _int(rng, 64) for _ in range(rng.choice([0, 1, 4, 30]))}
        assert rec.header(profile, library) == _mcap(Header(profile=profile, library=library))
        assert rec.schema(i16, name, enc, data) == \
            _mcap(Schema(id=i16, name=name, encoding=enc, data=data))
        assert rec.channel(i16, i16 ^ 1, name, enc, meta) == \
            _mcap(Channel(id=i16, schema_id=i16 ^ 1, topic=name, message_encoding=enc,
                          metadata=meta))
        assert rec.metadata(name, meta) == _mcap(Metadata(name=name, metadata=meta))
        assert rec.data_end(i32) == _mcap(DataEnd(data_section_crc=i32))
        ints = [_int(rng, b) for b in (64, 16, 32, 32, 32, 32, 64, 64)]
        assert rec.statistics(*ints, counts) == _mcap(Statistics(
            message_count=ints[0], schema_count=ints[1], channel_count=ints[2],
            attachment_count=ints[3], metadata_count=ints[4], chunk_count=ints[5],
            message_start_time=ints[6], message_end_time=ints[7],
            channel_message_counts=counts))
        q = [_int(rng, 64) for _ in range(7)]
        assert rec.chunk_index(q[0], q[1], q[2], q[3], counts, q[4], enc, q[5], q[6]) == \
            _mcap(ChunkIndex(message_start_time=q[0], message_end_time=q[1],
                             chunk_start_offset=q[2], chunk_length=q[3],
                             message_index_offsets=counts, message_index_length=q[4],
                             compression=enc, compressed_size=q[5], uncompressed_size=q[6]))
        assert rec.metadata_index(q[0], q[1], name) == \
            _mcap(MetadataIndex(offset=q[0], length=q[1], name=name))
        op = _int(rng, 8)
        assert rec.summary_offset(op, q[2], q[3]) == \
            _mcap(SummaryOffset(group_opcode=op, group_start=q[2], group_length=q[3]))
        assert rec.footer(q[4], q[5], i32) == \
            _mcap(Footer(summary_start=q[4], summary_offset_start=q[5], summary_crc=i32))


def test_opcodes_are_the_mcap_packages():
    from mcap.opcode import Opcode
    for name in ("HEADER", "FOOTER", "SCHEMA", "CHANNEL", "MESSAGE", "CHUNK", "MESSAGE_INDEX",
                 "CHUNK_INDEX", "STATISTICS", "METADATA", "METADATA_INDEX", "SUMMARY_OFFSET",
                 "DATA_END"):
        assert getattr(rec, name) == getattr(Opcode, name), name
