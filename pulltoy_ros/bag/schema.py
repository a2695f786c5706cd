"""
Message definitions exactly as rosbag2 (Jazzy) stores them in an MCAP ``ros2msg`` schema.

rosbag2's ``LocalMessageDefinitionSource`` concatenates the type's own ``.msg`` text with
every dependency, depth first, each once, dependencies of a type in sorted order, each
preceded by a newline, a line of 80 ``=`` and ``MSG: pkg/Type``. The texts come from
``share/<pkg>/msg/<Type>.msg`` of the installed message packages; the RIHS01 type hash
from the ``.json`` next to it.
"""

from __future__ import annotations

import functools
import json
import os
from pathlib import Path
import re
import sys

from pulltoy_ros.bag.errors import SchemaError

DELIMITER = '=' * 80 + '\n'
SCHEMA_ENCODING = 'ros2msg'

# Same pattern and primitive set as rosbag2_cpp (local_message_definition_source.cpp).
_FIELD_TYPE = re.compile(r'(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+')
_PRIMITIVES = frozenset({
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16',
    'int32', 'uint32', 'int64', 'uint64', 'string'})
_ROS_NAME = r'[a-zA-Z][a-zA-Z0-9_]*'
_NAME = re.compile(rf'^({_ROS_NAME})/(?:({_ROS_NAME})/)?({_ROS_NAME})$')


def share_dirs() -> list[Path]:
    """Prefixes' ``share`` folders: ``AMENT_PREFIX_PATH`` first, then the interpreter's."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    return [Path(prefix) / 'share' for prefix in prefixes]


def _split(type_name: str) -> tuple[str, str, str]:
    match = _NAME.match(type_name)
    if not match:
        raise SchemaError(f'message type {type_name!r} is not of the form pkg/msg/Type')
    package, namespace, name = match.groups()
    return package, namespace or 'msg', name


@functools.lru_cache(maxsize=None)
def definition_file(type_name: str, suffix: str = '.msg') -> Path:
    """Path of ``share/<pkg>/<ns>/<Type><suffix>`` for ``pkg/Type`` or ``pkg/ns/Type``."""
    package, namespace, name = _split(type_name)
    for share in share_dirs():
        candidate = share / package / namespace / f'{name}{suffix}'
        if candidate.is_file():
            return candidate
    searched = ', '.join(str(s) for s in share_dirs())
    raise SchemaError(f'no {package}/{namespace}/{name}{suffix} under {searched} '
                      '(is the message package installed, AMENT_PREFIX_PATH set?)')


def dependencies(text: str, package: str) -> list[str]:
    """Sorted field types of a ``.msg`` text that are messages, as ``pkg/Type``."""
    found = set()
    for match in _FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type in _PRIMITIVES:
            continue
        found.add(field_type if '/' in field_type else f'{package}/{field_type}')
    return sorted(found)


@functools.lru_cache(maxsize=None)
def message_definition(type_name: str) -> str:
    """Return the complete ``ros2msg`` text rosbag2 writes for ``type_name``."""
    seen: set[str] = set()

    def append(name: str) -> str:
        path = definition_file(name)
        text = path.read_bytes().decode('utf-8')
        result = text
        for dependency in dependencies(text, _split(name)[0]):
            if dependency not in seen:
                seen.add(dependency)
                result += '\n' + DELIMITER + f'MSG: {dependency}\n' + append(dependency)
        return result

    return append(type_name)


@functools.lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """Return the ``RIHS01_...`` hash of ``type_name`` from its type description."""
    path = definition_file(type_name, '.json')
    try:
        hashes = json.loads(path.read_text())['type_hashes']
        package, namespace, name = _split(type_name)
        wanted = f'{package}/{namespace}/{name}'
        return next(h['hash_string'] for h in hashes if h['type_name'] == wanted)
    except (KeyError, StopIteration, ValueError, TypeError):
        raise SchemaError(f'{path}: no type hash for {type_name}') from None
