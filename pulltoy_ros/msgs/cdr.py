"""
The XCDR1 little-endian layout of the graph's Jazzy messages, one message at a time.

A serialized message is a 4-byte encapsulation header, then fields aligned to their size
relative to the end of that header, strings as a uint32 length (with the NUL) and the
bytes. The lockstep nodes publish and subscribe raw (``publish(bytes)``,
``create_subscription(..., raw=True)``) with these: :class:`OdometryLayout`,
:func:`decode_odometry`, :func:`header_frame_id`, the Float64 / Twist pairs and the
DiagnosticStatus reader, because building and deserializing the rclpy message objects
cost more per step than the whole physics step. The bag analysis reads the same fields
of a whole chunk at once (:mod:`pulltoy_ros.bag.cdr_columns`) from the offsets here.
Bytes that do not fit the layout raise :class:`~pulltoy_ros.msgs.errors.MessageError`.
"""

from __future__ import annotations

import struct
from typing import Mapping

from pulltoy_ros.msgs.errors import MessageError

ENCAPSULATION = 4
CDR_LE = 1
HEADER = bytes((0, CDR_LE, 0, 0))  # encapsulation: CDR little-endian, no options
HEADER_FRAME_ID = 8  # body offset of a std_msgs/Header's frame_id (after the stamp)

# nav_msgs/Odometry after the two frame strings: pose (position, orientation),
# 36 covariances, twist (linear, angular), 36 covariances; offsets from the pose start.
ODOMETRY_POSE_TWIST = 680
ODOMETRY_FIELDS = (('x', 0), ('y', 8), ('qx', 24), ('qy', 32), ('qz', 40), ('qw', 48),
                   ('vx', 344), ('vy', 352), ('wz', 384))
# Those nine fields, read by one unpack (pad bytes skip z, covariances, vz, wx, wy).
_ODOMETRY_UNPACK = struct.Struct('<2d8x4d288x2d24xd')


def aligned(position, width: int):
    """Round ``position`` (an int or an int array) up to a multiple of ``width`` (2**k)."""
    return (position + (width - 1)) & ~(width - 1)


class OdometryLayout:
    """
    nav_msgs/Odometry in fixed frame ids: serialized in one ``struct.pack``, read in one unpack.

    Covariances, z and the unused twist components are zero (pad bytes), as in the
    messages the sim builds; :meth:`encode` takes the nine fields of
    :data:`ODOMETRY_FIELDS` in that order and :meth:`fields` gives them back.
    """

    def __init__(self, frame_id: str, child_frame_id: str):
        frame = frame_id.encode() + b'\0'
        child = child_frame_id.encode() + b'\0'
        child_at = aligned(12 + len(frame), 4)
        pose_at = aligned(child_at + 4 + len(child), 8)
        self._head = (HEADER, len(frame), frame, len(child), child)
        self._struct = struct.Struct(
            f'<4siII{len(frame)}s{child_at - 12 - len(frame)}xI{len(child)}s'
            f'{pose_at - child_at - 4 - len(child)}x2d8x4d288x2d24xd288x')
        # What sits between the stamp and the pose: the two frame ids, as encode writes them.
        self.frames = self.encode(0, *[0.0] * len(ODOMETRY_FIELDS))[12:ENCAPSULATION + pose_at]
        self.pose_at = ENCAPSULATION + pose_at  # byte offset of the pose in the message
        # Which of those bytes carry the frame ids (lengths and text), not alignment padding:
        # rclpy's serializer leaves its padding bytes as they were in memory.
        significant = bytearray(len(self.frames))
        significant[:4 + len(frame)] = b'\1' * (4 + len(frame))
        significant[child_at - 8:child_at - 4 + len(child)] = b'\1' * (4 + len(child))
        self.significant = bytes(significant)

    def encode(self, stamp_ns: int, x: float, y: float, qx: float, qy: float, qz: float,
               qw: float, vx: float, vy: float, wz: float) -> bytes:
        head, frame_length, frame, child_length, child = self._head
        return self._struct.pack(head, stamp_ns // 1_000_000_000, stamp_ns % 1_000_000_000,
                                 frame_length, frame, child_length, child,
                                 x, y, qx, qy, qz, qw, vx, vy, wz)

    def fields(self, data: bytes) -> tuple[float, ...]:
        """:func:`decode_odometry` of ``data``, by one unpack when it has these frame ids."""
        if (len(data) < self._struct.size or data[1] != CDR_LE
                or data[12:self.pose_at] != self.frames):
            return decode_odometry(data)
        return _ODOMETRY_UNPACK.unpack_from(data, self.pose_at)


def _check(data: bytes, minimum: int, what: str) -> None:
    if len(data) < ENCAPSULATION + minimum or data[1] != CDR_LE:
        raise MessageError(f'a {what} message is not little-endian CDR or is cut short '
                           f'({len(data)} bytes)')


def frame_id_field(frame_id: str) -> bytes:
    """Return ``frame_id`` as a serialized Header carries it: length, text, NUL."""
    return struct.pack('<I', len(frame_id) + 1) + frame_id.encode() + b'\0'


def header_frame_id(data: bytes) -> str:
    """Return ``header.frame_id`` of one serialized message that starts with a Header."""
    _check(data, HEADER_FRAME_ID + 4, 'stamped')
    (length,) = struct.unpack_from('<I', data, ENCAPSULATION + HEADER_FRAME_ID)
    start = ENCAPSULATION + HEADER_FRAME_ID + 4
    if start + length > len(data):
        raise MessageError('a stamped message is cut short in its frame_id')
    return data[start:start + length].rstrip(b'\0').decode(errors='replace')


def in_frame(data: bytes, frame: bytes) -> bool:
    """
    Whether a serialized stamped message's ``header.frame_id`` is ``frame``.

    ``frame`` is :func:`frame_id_field` of the name, made once: a comparison of bytes,
    cheap enough for every message of a lockstep loop.
    """
    at = ENCAPSULATION + HEADER_FRAME_ID
    return data[at:at + len(frame)] == frame


def odometry_stamp(data: bytes) -> int:
    """Header stamp (int ns) of one serialized Odometry."""
    _check(data, 8, 'Odometry')
    sec, nanosec = struct.unpack_from('<iI', data, ENCAPSULATION)
    return sec * 1_000_000_000 + nanosec


def decode_odometry(data: bytes) -> tuple[float, ...]:
    """Return the nine :data:`ODOMETRY_FIELDS` of one serialized Odometry, in order."""
    _check(data, 16, 'Odometry')
    (frame_length,) = struct.unpack_from('<I', data, ENCAPSULATION + HEADER_FRAME_ID)
    child_at = ENCAPSULATION + aligned(12 + frame_length, 4)
    if child_at + 4 > len(data):
        raise MessageError('an Odometry message is cut short')
    (child_length,) = struct.unpack_from('<I', data, child_at)
    pose_at = ENCAPSULATION + aligned(child_at - ENCAPSULATION + 4 + child_length, 8)
    if pose_at + ODOMETRY_POSE_TWIST > len(data):
        raise MessageError('an Odometry message is cut short')
    return _ODOMETRY_UNPACK.unpack_from(data, pose_at)


_DOUBLE = struct.Struct('<4sd')
_TWIST = struct.Struct('<4sd32xd')  # linear.x, (linear.y/z, angular.x/y), angular.z
TWIST_SIZE = 48  # bytes of a Twist's body
TWIST_LINEAR_X, TWIST_ANGULAR_Z = 0, 40  # their body offsets


def encode_float64(value: float) -> bytes:
    """Return one serialized std_msgs/Float64."""
    return _DOUBLE.pack(HEADER, value)


def decode_float64(data: bytes) -> float:
    """Return the value of one serialized std_msgs/Float64."""
    _check(data, 8, 'Float64')
    return _DOUBLE.unpack_from(data)[1]


def encode_twist(linear_x: float, angular_z: float) -> bytes:
    """Return a serialized geometry_msgs/Twist with only ``linear.x``, ``angular.z`` set."""
    return _TWIST.pack(HEADER, linear_x, angular_z)


def decode_twist(data: bytes) -> tuple[float, float]:
    """(linear.x, angular.z) of one serialized geometry_msgs/Twist."""
    _check(data, TWIST_SIZE, 'Twist')
    return _TWIST.unpack_from(data)[1:]


def diagnostic_array(stamp_ns: int, status: bytes) -> bytes:
    """
    Return a serialized diagnostic_msgs/DiagnosticArray holding one serialized status.

    The status body is copied as it is: it starts 4-aligned after the array's header and
    sequence length, and 4 is the widest alignment inside a DiagnosticStatus.
    """
    _check(status, 1, 'DiagnosticStatus')
    return (HEADER + struct.pack('<iIIxxxxI', stamp_ns // 1_000_000_000,
                                 stamp_ns % 1_000_000_000, 1, 1) + status[ENCAPSULATION:])


def encode_diagnostic_status(level: int, name: str, message: str, values: Mapping[str, str],
                             hardware_id: str = '') -> bytes:
    """Return one serialized diagnostic_msgs/DiagnosticStatus (:func:`diagnostic_status`)."""
    parts = [HEADER, bytes((level,))]
    size = 1  # of the body so far: each string's length is 4-aligned from the body's start

    def put(length: int, text: bytes = b'') -> None:
        nonlocal size
        padding = b'\0' * (-size % 4)
        parts.extend((padding, struct.pack('<I', length), text))
        size += len(padding) + 4 + len(text)

    def put_string(text: str) -> None:
        data = text.encode() + b'\0'
        put(len(data), data)

    for text in (name, message, hardware_id):
        put_string(text)
    put(len(values))
    for key, value in values.items():
        put_string(key)
        put_string(value)
    return b''.join(parts)


def diagnostic_status(data: bytes) -> tuple[str, dict[str, str]]:
    """diagnostic_msgs/DiagnosticStatus: ``(name, {key: value})`` of one message."""
    if len(data) < ENCAPSULATION + 1 or data[1] != CDR_LE:
        raise MessageError('a DiagnosticStatus message is not little-endian CDR')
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
        raise MessageError('a DiagnosticStatus message is cut short') from None
    return name, values
