"""Q-table files: round trip, atomic save, and every refusal names the file and field."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.core.errors import QTableError
from pulltoy_ros.core.qtable import args_from_metadata, FORMAT_VERSION, load_table, save_table
import pytest

ARGS = LearnerArgs(init='zero', alpha=0.3)


def table():
    return np.random.default_rng(0).random((8, 11520))


def test_round_trip_keeps_table_and_metadata(tmp_path: Path):
    path = tmp_path / 'q.npz'
    original = table()
    save_table(path, original, ARGS, episodes=42)
    loaded, meta = load_table(path, ARGS)
    np.testing.assert_array_equal(loaded, original)
    assert loaded.flags.c_contiguous
    assert meta['format_version'] == FORMAT_VERSION
    assert meta['task'] == 'ball' and meta['actions'] == 'uneven'
    assert meta['hyper']['alpha'] == 0.3 and meta['episodes'] == 42
    assert meta['robot'] == 'vss'
    assert args_from_metadata(path, meta) == ARGS


def test_the_metadata_of_a_saved_table_has_not_changed(tmp_path: Path):
    # The SHA-1 of the metadata string, computed on main at e29053c, when LearnerArgs'
    # choice fields were still plain strings: the enums must write the same bytes.
    args = LearnerArgs(task='defense', actions='fine', target='switch', init='zero',
                       scenario='random')
    path = tmp_path / 'q.npz'
    save_table(path, np.zeros((32, 11520)), args, episodes=7)
    with np.load(path) as data:
        meta = str(data['metadata'])
    assert '"task": "defense"' in meta and '"scenario": "random"' in meta
    assert hashlib.sha1(meta.encode()).hexdigest() == '1e1930ce55b7a6d69ed3650e65872879a5417915'


def test_a_table_of_another_robot_is_refused_by_name_unless_allowed(tmp_path: Path):
    path = tmp_path / 'q.npz'
    save_table(path, table(), ARGS, 'ideal')
    assert load_table(path, ARGS)[1]['robot'] == 'ideal'
    assert load_table(path, ARGS, 'ideal')[0].any()
    with pytest.raises(QTableError, match='q.npz: field "robot" is \'ideal\', the world is '
                                          "robot 'vss'; .*--allow-other-robot"):
        load_table(path, ARGS, 'vss')
    assert load_table(path, ARGS, 'vss', allow_other_robot=True)[0].any()


def test_a_table_from_before_robot_profiles_was_trained_on_the_ideal_robot(tmp_path: Path):
    path = tmp_path / 'q.npz'
    save_table(path, table(), ARGS)
    with np.load(path) as data:
        meta = json.loads(str(data['metadata']))
        values = data['table']
    del meta['robot']
    with open(path, 'wb') as stream:
        np.savez(stream, table=values, metadata=np.array(json.dumps(meta)))
    assert load_table(path, ARGS, 'ideal')[0].any()
    with pytest.raises(QTableError, match='field "robot" is \'ideal\''):
        load_table(path, ARGS, 'vss')


def test_save_leaves_no_temporary_file_and_replaces_the_old_one(tmp_path: Path):
    path = tmp_path / 'q.npz'
    save_table(path, np.zeros((8, 11520)), ARGS)
    save_table(path, table(), ARGS)
    assert [p.name for p in tmp_path.iterdir()] == ['q.npz']
    assert load_table(path, ARGS)[0].any()


def test_a_failed_save_keeps_the_previous_file(tmp_path: Path):
    path = tmp_path / 'q.npz'
    save_table(path, table(), ARGS)
    with pytest.raises(ValueError):
        save_table(path, np.array([['not a number']]), ARGS)
    assert [p.name for p in tmp_path.iterdir()] == ['q.npz']
    np.testing.assert_array_equal(load_table(path, ARGS)[0], table())


@pytest.mark.parametrize('change, field', [
    ({'task': 'offense'}, 'task'), ({'actions': 'even'}, 'actions'),
    ({'ball_edges': (0.1, 0.2, 0.6)}, 'ball_edges'), ({'goal_reach': 0.3}, 'goal_reach')])
def test_mismatched_metadata_is_refused_naming_the_field(tmp_path: Path, change, field):
    path = tmp_path / 'q.npz'
    save_table(path, table(), ARGS)
    other = LearnerArgs(**{**ARGS.__dict__, **change})
    with pytest.raises(QTableError, match=f'q.npz: field "{field}"'):
        load_table(path, other)


def test_changed_hyper_parameters_are_accepted(tmp_path: Path):
    path = tmp_path / 'q.npz'
    save_table(path, table(), ARGS, episodes=7)
    loaded, meta = load_table(path, LearnerArgs(init='pulltoy', alpha=0.05))
    np.testing.assert_array_equal(loaded, table())  # the learned values, not a new init
    assert meta['hyper']['alpha'] == 0.3 and meta['episodes'] == 7  # what the file says


def test_truncated_file_is_refused(tmp_path: Path):
    path = tmp_path / 'q.npz'
    save_table(path, table(), ARGS)
    data = path.read_bytes()
    path.write_bytes(data[:len(data) // 2])
    with pytest.raises(QTableError, match='q.npz is missing, truncated or corrupt'):
        load_table(path, ARGS)


def test_missing_file_is_refused(tmp_path: Path):
    with pytest.raises(QTableError, match='nothere.npz is missing'):
        load_table(tmp_path / 'nothere.npz')


def test_pickled_object_is_refused(tmp_path: Path):
    path = tmp_path / 'q.npz'
    np.savez(path, table=table(), metadata=np.array([{'task': 'ball'}], dtype=object))
    with pytest.raises(QTableError, match='q.npz holds a pickled object'):
        load_table(path, ARGS)


def write_raw(path: Path, array: np.ndarray, meta: dict) -> None:
    np.savez(path, table=array, metadata=np.array(json.dumps(meta)))


def valid_meta():
    return {'format_version': FORMAT_VERSION, 'task': 'ball', 'actions': 'uneven',
            'ball_edges': [0.1, 0.3, 0.6], 'goal_edges': [0.3, 0.6, 1.0],
            'still_speed': 0.05, 'goal_reach': 0.2, 'num_states': 11520, 'num_actions': 8,
            'hyper': {}}


def test_other_format_version_is_refused(tmp_path: Path):
    path = tmp_path / 'q.npz'
    write_raw(path, table(), {**valid_meta(), 'format_version': 2})
    with pytest.raises(QTableError, match='field "format_version" is 2'):
        load_table(path, ARGS)


@pytest.mark.parametrize('array, meta, match', [
    (np.zeros((8, 100)), valid_meta(), 'field "table" has shape'),
    (np.zeros((8, 11520), dtype=np.float32), valid_meta(), 'float64'),
    (np.full((8, 11520), np.nan), valid_meta(), 'NaN'),
    (np.zeros((8, 11520)), None, 'field "metadata" is not JSON'),
])
def test_bad_table_or_metadata_is_refused(tmp_path: Path, array, meta, match):
    path = tmp_path / 'q.npz'
    if meta is None:
        np.savez(path, table=array, metadata=np.array('{not json'))
    else:
        write_raw(path, array, meta)
    with pytest.raises(QTableError, match=match):
        load_table(path, ARGS)


def test_missing_field_is_refused(tmp_path: Path):
    path = tmp_path / 'q.npz'
    np.savez(path, table=table())
    with pytest.raises(QTableError, match=r"lacks the field\(s\) \['metadata'\]"):
        load_table(path)
