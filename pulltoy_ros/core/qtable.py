"""
Q-table files: ``.npz`` holding ``table`` (float64, actions x states) and ``metadata``.

``metadata`` is a JSON string (a plain unicode array, so the file loads with
``allow_pickle=False``)::

    {"format_version": 1, "task": "ball", "actions": "uneven",
     "ball_edges": [...], "goal_edges": [...], "still_speed": 0.05, "goal_reach": 0.2,
     "num_states": 11520, "num_actions": 8,
     "hyper": {"alpha": ..., "gamma": ..., "init": ..., "seed": ..., ...},
     "robot": "vss", "episodes": 12345}

Loading refuses (:class:`QTableError`, naming the file and the field) a missing,
truncated or corrupt file, a pickled object, another format version, or a table whose
problem definition (task, action set, edges, still speed, goal reach, shape) differs from
the configuration. Given the robot of the world it will drive, loading also refuses a
table trained on another robot (``robot``; a file without one was trained on ``ideal``,
the only robot before profiles existed) unless ``allow_other_robot``: values learned
with one robot's dynamics are another policy on another. Hyper-parameters are recorded,
not checked: continuing with another
alpha is legitimate. Saving writes a temporary file in the same directory, fsyncs it and
renames it over the target, so a crash never leaves half a file.
"""

from __future__ import annotations

import dataclasses
import enum
import json
from pathlib import Path
from typing import Any
import zipfile

import numpy as np

from pulltoy_ros.core.actions import ActionSet
from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.core.errors import QTableError
from pulltoy_ros.core.files import atomic_output
from pulltoy_ros.core.robots import DEFAULT_ROBOT, ROBOT_BEFORE_PROFILES

FORMAT_VERSION = 1
PROBLEM_FIELDS = ('task', 'actions', 'target', 'ball_edges', 'goal_edges', 'still_speed',
                  'goal_reach')
# Problem fields added after format 1 came out, with the value a file without them means.
LATER_FIELDS = {'target': 'ball'}


def table_metadata(table: np.ndarray, args: LearnerArgs, robot: str = DEFAULT_ROBOT,
                   **extra: Any) -> dict[str, Any]:
    hyper = {k: v for k, v in dataclasses.asdict(args).items() if k not in PROBLEM_FIELDS}
    meta = {'format_version': FORMAT_VERSION}
    meta.update({k: _plain(getattr(args, k)) for k in PROBLEM_FIELDS})
    meta.update(num_actions=int(table.shape[0]), num_states=int(table.shape[1]), hyper=hyper,
                robot=robot)
    meta.update(extra)
    return meta


def trained_robot(meta: dict[str, Any]) -> str:
    """Return the robot a table was trained on (``ideal`` for files from before profiles)."""
    return str(meta.get('robot', ROBOT_BEFORE_PROFILES))


def _plain(value):
    """Return a field's value as JSON reads it back: a tuple as a list, a choice as its string."""
    if isinstance(value, tuple):
        return list(value)
    return value.value if isinstance(value, enum.Enum) else value


def save_table(path: str | Path, table: np.ndarray, args: LearnerArgs,
               robot: str = DEFAULT_ROBOT, **extra: Any) -> None:
    """Write ``table`` and its metadata to ``path`` atomically (temp file, fsync, rename)."""
    path = Path(path)
    meta = json.dumps(table_metadata(table, args, robot, **extra), sort_keys=True)
    with atomic_output(path) as temporary, temporary.open('wb') as handle:
        np.savez(handle, table=np.asarray(table, dtype=np.float64), metadata=np.array(meta))


def load_table(path: str | Path, args: LearnerArgs | None = None, robot: str | None = None,
               allow_other_robot: bool = False) -> tuple[np.ndarray, dict[str, Any]]:
    """Table and metadata from ``path``, checked against ``args`` and ``robot`` when given."""
    path = Path(path)
    if path.is_file() and not zipfile.is_zipfile(path):
        raise QTableError(f'Q-table file {path} is missing, truncated or corrupt: not an .npz '
                          '(zip) archive')
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = {'table', 'metadata'} - set(data.files)
            if missing:
                raise QTableError(f'Q-table file {path} lacks the field(s) {sorted(missing)}')
            table = np.ascontiguousarray(data['table'])
            meta_text = data['metadata']
    except QTableError:
        raise
    except ValueError as error:
        # numpy says "Object arrays cannot be loaded when allow_pickle=False".
        raise QTableError(f'Q-table file {path} holds a pickled object or a bad array '
                          f'({error}); refusing to load it') from None
    except (OSError, EOFError, zipfile.BadZipFile, KeyError) as error:
        raise QTableError(f'Q-table file {path} is missing, truncated or corrupt: '
                          f'{error}') from None
    try:
        meta = json.loads(str(meta_text))
    except json.JSONDecodeError as error:
        raise QTableError(f'Q-table file {path}: field "metadata" is not JSON ({error})') from None
    if not isinstance(meta, dict):
        raise QTableError(f'Q-table file {path}: field "metadata" is not a JSON object')
    version = meta.get('format_version')
    if version != FORMAT_VERSION:
        raise QTableError(f'Q-table file {path}: field "format_version" is {version!r}, '
                          f'this code reads version {FORMAT_VERSION}')
    if table.dtype != np.float64 or table.ndim != 2:
        raise QTableError(f'Q-table file {path}: field "table" must be a 2-D float64 array, '
                          f'got {table.dtype} {table.shape}')
    if table.shape != (meta.get('num_actions'), meta.get('num_states')):
        raise QTableError(f'Q-table file {path}: field "table" has shape {table.shape}, the '
                          f'metadata says ({meta.get("num_actions")}, {meta.get("num_states")})')
    if not np.isfinite(table).all():
        raise QTableError(f'Q-table file {path}: field "table" holds NaN or inf')
    if args is not None:
        check_metadata(path, meta, args, table.shape)
    if robot is not None and not allow_other_robot and trained_robot(meta) != robot:
        raise QTableError(f'Q-table file {path}: field "robot" is {trained_robot(meta)!r}, '
                          f'the world is robot {robot!r}; a table is refused on another robot '
                          'unless allowed (--allow-other-robot, allow_other_robot:=true)')
    return table, meta


def args_from_metadata(path: str | Path, meta: dict[str, Any], **overrides: Any) -> LearnerArgs:
    """Rebuild the LearnerArgs a table was trained with (problem and hyper-parameters)."""
    known = {f.name for f in dataclasses.fields(LearnerArgs)}
    values = {k: v for k, v in meta.get('hyper', {}).items() if k in known}
    values.update({k: tuple(v) if isinstance(v, list) else v
                   for k, v in meta.items() if k in PROBLEM_FIELDS})
    values.update(overrides)
    try:
        return LearnerArgs(**values)
    except (TypeError, ValueError) as error:
        raise QTableError(f'Q-table file {path}: metadata does not describe a valid '
                          f'configuration ({error})') from None


def check_metadata(path: Path, meta: dict[str, Any], args: LearnerArgs,
                   shape: tuple[int, ...]) -> None:
    """Raise QTableError naming the first problem field of ``meta`` that differs from args."""
    for name in PROBLEM_FIELDS:
        expected = _plain(getattr(args, name))
        recorded = meta.get(name, LATER_FIELDS.get(name))
        if recorded != expected:
            raise QTableError(f'Q-table file {path}: field "{name}" is {recorded!r} but '
                              f'the configuration has {expected!r}')
    actions = ActionSet.make(args.actions).size
    if shape[0] != actions:
        raise QTableError(f'Q-table file {path}: field "table" has {shape[0]} actions, the '
                          f'{args.actions} set has {actions}')
