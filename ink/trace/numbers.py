"""The one Protobuf message of InK's own in a trace, ``ink.Numbers`` on ``/viz/numbers``: the
numbers a run is plotted by (samples per goal, belief-set size, expected cost), in a form that
rerun's MCAP importer decodes by reflection (it reads Protobuf, not JSON) and Foxglove plots.

Protobuf's wire format for four scalar fields is a few lines, so it is written here rather than by
the ``protobuf`` package (not a dependency of InK's): the schema is a ``FileDescriptorSet``
(what MCAP's protobuf profile stores), built once from the field list below; a message is each
present field's tag and value. Field numbers never change (readers decode by them).
"""

from __future__ import annotations

import struct

#: (number, name, wire type): 0 varint (uint32), 1 double
FIELDS = ((1, "goal", 0), (2, "samples_per_goal", 1), (3, "belief_size", 1), (4, "expected_cost", 1))
NAME = "ink.Numbers"
_TYPES = {0: 13, 1: 1}  # FieldDescriptorProto.Type: TYPE_UINT32 = 13, TYPE_DOUBLE = 1


def _varint(n: int) -> bytes:
    out = bytearray()
    while True:
        byte, n = n & 0x7F, n >> 7
        out.append(byte | (0x80 if n else 0))
        if not n:
            return bytes(out)


def _field(number: int, value: bytes | str | int) -> bytes:
    """A length-delimited field (bytes, str) or a varint field (int)."""
    if isinstance(value, int):
        return _varint(number << 3) + _varint(value)
    data = value.encode() if isinstance(value, str) else value
    return _varint(number << 3 | 2) + _varint(len(data)) + data


def descriptor_set() -> bytes:
    """The ``FileDescriptorSet`` of ``ink.Numbers`` (proto2: a field that is absent is absent,
    not zero)."""
    fields = b"".join(_field(2, _field(1, name) + _field(3, number) + _field(4, 1) + _field(5, _TYPES[wire])
                                + _field(10, name))  # name, number, LABEL_OPTIONAL, type, json_name
                      for number, name, wire in FIELDS)
    message = _field(1, NAME.split(".")[-1]) + fields
    file = _field(1, "ink/numbers.proto") + _field(2, NAME.split(".")[0]) + _field(4, message) + _field(12, "proto2")
    return _field(1, file)


def encode(**values: float | int | None) -> bytes:
    """One ``ink.Numbers`` message of the fields given (``None``: absent)."""
    out = bytearray()
    for number, name, wire in FIELDS:
        v = values.pop(name, None)
        if v is None:
            continue
        out += _varint(number << 3 | wire) + (_varint(int(v)) if wire == 0 else struct.pack("<d", float(v)))
    if values:
        raise TypeError(f"ink.Numbers has no field {sorted(values)[0]!r}")
    return bytes(out)
