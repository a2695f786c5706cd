"""
Vectorized reads of the few CDR fields the analysis needs, straight from bag chunks.

Every function takes a :class:`~pulltoy_ros.bag.reader.Batch` (payload offsets into one
decompressed chunk) and gathers fields with numpy, following the XCDR1 little-endian
layout of the Jazzy message types: a 4-byte encapsulation header, then fields aligned to
their size relative to the end of that header, strings as a uint32 length (with the NUL)
and the bytes. Decoding a million messages this way takes well under a second, where
``rclpy.serialization.deserialize_message`` takes minutes.
"""

from __future__ import annotations

import struct

import numpy as np

from pulltoy_ros.bag.errors import BagError
from pulltoy_ros.bag.reader import Batch

ENCAPSULATION = 4
CDR_LE = 1


def _gather(data: np.ndarray, positions: np.ndarray, dtype: str) -> np.ndarray:
    width = np.dtype(dtype).itemsize
    return data[positions[:, None] + np.arange(width)].view(dtype).ravel()


def _align(position: np.ndarray, width: int) -> np.ndarray:
    return (position + (width - 1)) & ~(width - 1)


def _base(batch: Batch, minimum: int, what: str) -> np.ndarray:
    """Start of each CDR body; checks the encapsulation is little-endian CDR."""
    if np.any(batch.length < ENCAPSULATION + minimum):
        raise BagError(f'{batch.topic}: a {what} message is shorter than its fixed fields')
    if np.any(batch.data[batch.offset + 1] != CDR_LE):
        raise BagError(f'{batch.topic}: {what} messages are not little-endian CDR')
    return batch.offset + ENCAPSULATION


def _after_header(batch: Batch, base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Header stamp (int ns) and the body position just after ``frame_id``."""
    sec = _gather(batch.data, base, '<i4').astype(np.int64)
    nanosec = _gather(batch.data, base + 4, '<u4').astype(np.int64)
    frame_length = _gather(batch.data, base + 8, '<u4').astype(np.int64)
    return sec * 1_000_000_000 + nanosec, 12 + frame_length


def odometry(batch: Batch) -> dict[str, np.ndarray]:
    """nav_msgs/Odometry: stamp (ns), x, y, quaternion, body twist (vx, vy, wz)."""
    base = _base(batch, 680, 'Odometry')
    stamp, position = _after_header(batch, base)
    position = _align(position, 4)
    child_length = _gather(batch.data, base + position, '<u4').astype(np.int64)
    pose = base + _align(position + 4 + child_length, 8)
    if np.any(pose - batch.offset + 680 > batch.length):
        raise BagError(f'{batch.topic}: an Odometry message is cut short')
    fields = {'stamp': stamp}
    for name, at in (('x', 0), ('y', 8), ('qx', 24), ('qy', 32), ('qz', 40), ('qw', 48),
                     ('vx', 344), ('vy', 352), ('wz', 384)):
        fields[name] = _gather(batch.data, pose + at, '<f8')
    return fields


def pose_stamped(batch: Batch) -> dict[str, np.ndarray]:
    """geometry_msgs/PoseStamped: stamp (ns), x, y, quaternion."""
    base = _base(batch, 72, 'PoseStamped')
    stamp, position = _after_header(batch, base)
    pose = base + _align(position, 8)
    if np.any(pose - batch.offset + 56 > batch.length):
        raise BagError(f'{batch.topic}: a PoseStamped message is cut short')
    fields = {'stamp': stamp}
    for name, at in (('x', 0), ('y', 8), ('qx', 24), ('qy', 32), ('qz', 40), ('qw', 48)):
        fields[name] = _gather(batch.data, pose + at, '<f8')
    return fields


def float64(batch: Batch) -> np.ndarray:
    """std_msgs/Float64: the values."""
    return _gather(batch.data, _base(batch, 8, 'Float64'), '<f8')


def twist(batch: Batch) -> dict[str, np.ndarray]:
    """geometry_msgs/Twist: linear x and angular z."""
    base = _base(batch, 48, 'Twist')
    return {'vx': _gather(batch.data, base, '<f8'), 'wz': _gather(batch.data, base + 40, '<f8')}


def diagnostic_status(data: bytes) -> tuple[str, dict[str, str]]:
    """diagnostic_msgs/DiagnosticStatus: ``(name, {key: value})`` of one message."""
    if len(data) < ENCAPSULATION + 1 or data[1] != CDR_LE:
        raise BagError('a DiagnosticStatus message is not little-endian CDR')
    body = memoryview(data)[ENCAPSULATION:]
    position = 1  # level (byte)

    def string() -> str:
        nonlocal position
        position = (position + 3) & ~3
        (length,) = struct.unpack_from('<I', body, position)
        text = bytes(body[position + 4:position + 3 + length]).decode('utf-8', 'replace')
        position += 4 + length
        return text

    try:
        name = string()
        string()  # message
        string()  # hardware_id
        position = (position + 3) & ~3
        (count,) = struct.unpack_from('<I', body, position)
        position += 4
        values = {}
        for _ in range(count):
            key = string()
            values[key] = string()
    except struct.error:
        raise BagError('a DiagnosticStatus message is cut short') from None
    return name, values
