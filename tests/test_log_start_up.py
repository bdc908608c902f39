"""What a logged run reads without the heavy imports, checked against the libraries that
know: the protobuf schema bytes against ``google.protobuf.descriptor_pb2``, the package
versions against ``importlib.metadata``."""

from __future__ import annotations

import random
from importlib import metadata

import pytest
from google.protobuf import descriptor_pb2

from verifier import versions
from verifier.log.protobuf import PROTO_TYPES, file_descriptor_set


def _descriptor_pb2(package: str, message: str, fields) -> bytes:
    fd = descriptor_pb2.FileDescriptorProto(name=f"{package}/{message}.proto", package=package,
                                            syntax="proto3")
    msg = fd.message_type.add(name=message)
    for number, (name, ty) in enumerate([("t", "Real"), *fields], start=1):
        msg.field.add(name=name, number=number, type=PROTO_TYPES[ty][1],
                      label=descriptor_pb2.FieldDescriptorProto.LABEL_OPTIONAL)
    fds = descriptor_pb2.FileDescriptorSet()
    fds.file.append(fd)
    return fds.SerializeToString(deterministic=True)


def test_schema_bytes_are_protobufs():
    rng = random.Random(3)
    cases = [("balancing_robot", "Plant", []),
             ("balancing_robot", "Sensors", [("theta", "Real"), ("n", "Integer"),
                                             ("fallen", "Boolean")])]
    for n in (1, 5, 16, 17, 130, 300):   # field numbers and lengths past one varint byte
        fields = [(f"v{i}_" + "x" * rng.randint(0, 140), rng.choice(list(PROTO_TYPES)))
                  for i in range(n)]
        cases.append(("p" * rng.randint(1, 200), "M" + "m" * rng.randint(0, 130), fields))
    for package, message, fields in cases:
        assert file_descriptor_set(package, message, fields) == \
            _descriptor_pb2(package, message, fields)
    parsed = descriptor_pb2.FileDescriptorSet.FromString(file_descriptor_set(*cases[1]))
    assert [f.name for f in parsed.file[0].message_type[0].field] == ["t", "theta", "n", "fallen"]


def test_versions_are_importlib_metadatas():
    names = sorted({d.metadata["Name"] for d in metadata.distributions()})
    assert len(names) > 20
    for name in names + ["pyyaml", "PyYAML", "Zstandard"]:
        assert versions.version(name) == metadata.version(name), name


def test_an_unknown_distribution_is_refused_like_importlib_metadata():
    with pytest.raises(versions.PackageNotFoundError):
        versions.version("no-such-distribution-here")
    with pytest.raises(metadata.PackageNotFoundError):
        metadata.version("no-such-distribution-here")
