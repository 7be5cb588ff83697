"""UDP packet codec: round trip, exact layout, every malformed case."""
import struct

import numpy as np
import pytest

from cuesim_bridge import (
    PACKET_SIZE,
    TYPE_COMMAND,
    TYPE_MEASURED,
    ProtocolError,
    decode_command,
    decode_measured,
    decode_packet,
    encode_command,
    encode_measured,
)

pytestmark = pytest.mark.parallel

POSE = [0.01, -0.02, 0.03, 0.1, -0.2, 0.05]


def test_round_trip_command_and_measured():
    data = encode_command(7, 30_000_000, POSE)
    assert len(data) == PACKET_SIZE == 68
    packet = decode_command(data)
    assert (packet.type, packet.sequence, packet.stamp_ns) == (TYPE_COMMAND, 7, 30_000_000)
    assert packet.pose.tolist() == POSE
    measured = decode_measured(encode_measured(0xFFFFFFFF, 2**62, POSE))
    assert (measured.type, measured.sequence, measured.stamp_ns) == (TYPE_MEASURED, 0xFFFFFFFF, 2**62)


def test_layout_is_the_documented_one():
    data = encode_command(1, 2, POSE)
    assert data[:4] == b"CSIM" and data[4] == 1 and data[5] == TYPE_COMMAND
    assert struct.unpack_from("<HIq", data, 6) == (0, 1, 2)
    assert list(struct.unpack_from("<6d", data, 20)) == POSE


def _patched(offset, fmt, value):
    data = bytearray(encode_command(1, 2, POSE))
    struct.pack_into(fmt, data, offset, value)
    return bytes(data)


@pytest.mark.parametrize("data, field", [
    (b"", "size"),
    (encode_command(1, 2, POSE)[:-1], "size"),
    (encode_command(1, 2, POSE) + b"\0", "size"),
    (b"XSIM" + encode_command(1, 2, POSE)[4:], "magic"),
    (_patched(4, "<B", 2), "version"),
    (_patched(5, "<B", 9), "type"),
    (_patched(6, "<H", 1), "reserved"),
    (_patched(12, "<q", -1), "stamp_ns"),
    (_patched(20 + 8 * 3, "<d", float("nan")), "finite"),
    (_patched(20, "<d", float("inf")), "finite"),
])
def test_malformed_packets_raise_protocol_error(data, field):
    with pytest.raises(ProtocolError, match=field):
        decode_packet(data)


def test_wrong_type_for_the_receiver():
    with pytest.raises(ProtocolError, match="expected MEASURED"):
        decode_measured(encode_command(1, 2, POSE))
    with pytest.raises(ProtocolError, match="expected COMMAND"):
        decode_command(encode_measured(1, 2, POSE))


def test_protocol_error_is_a_value_error():
    assert issubclass(ProtocolError, ValueError)


@pytest.mark.parametrize("kwargs, field", [
    ({"sequence": -1}, "sequence"), ({"sequence": 2**32}, "sequence"), ({"stamp_ns": -5}, "stamp_ns"),
    ({"pose": POSE[:5]}, "6 values"), ({"pose": [float("nan")] * 6}, "finite"),
])
def test_encode_rejects_bad_fields(kwargs, field):
    args = {"sequence": 1, "stamp_ns": 2, "pose": POSE} | kwargs
    with pytest.raises(ProtocolError, match=field):
        encode_command(args["sequence"], args["stamp_ns"], args["pose"])


def test_decoded_pose_is_an_array():
    assert isinstance(decode_command(encode_command(0, 0, np.array(POSE))).pose, np.ndarray)
