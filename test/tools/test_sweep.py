"""``pulltoy sweep``: spec checks, and small sweeps on a private local Ray (2 CPUs)."""

from __future__ import annotations

import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

import numpy as np

from pulltoy_ros.core.args import LearnerArgs
from pulltoy_ros.core.errors import ConfigError
from pulltoy_ros.core.qtable import load_table
from pulltoy_ros.tools.cli import main
from pulltoy_ros.tools.sweep import build_spec, load_spec, read_table, run_sweep, TABLE
from pulltoy_ros.tools.sweep_report import sweep_report
import pytest
import yaml

TINY = {'num_worlds': 64, 'episodes': 200, 'eval_every': 100, 'eval_starts': 16,
        'init_episodes': 32, 'epsilon_decay_episodes': 100}


def spec_file(tmp_path: Path, grid, seeds=(1, 2), **extra) -> Path:
    path = tmp_path / 'spec.yaml'
    path.write_text(yaml.safe_dump({'seeds': list(seeds), 'common': TINY, 'grid': grid,
                                    **extra}))
    return path


def deterministic(records: list[dict]) -> list[dict]:
    """Drop from a table what depends on how it ran (wall times, workers, attempts)."""
    return [{k: v for k, v in r.items() if k != 'execution'} for r in records]


# -- the spec, no Ray -------------------------------------------------------------------


def test_a_grid_expands_to_every_combination_times_every_seed_in_spec_order():
    spec = build_spec({'seeds': 2, 'common': TINY,
                       'grid': [{'task': ['ball', 'offense'], 'init': ['zero', 'pulltoy']},
                                {'task': 'defense', 'ball_edges': [[0.1, 0.2]]}]}, 'spec')
    cells = [(r.settings['task'], r.settings.get('init'), r.seed) for r in spec.runs]
    assert cells == [(t, i, s) for t in ('ball', 'offense') for i in ('zero', 'pulltoy')
                     for s in (1, 2)] + [('defense', None, 1), ('defense', None, 2)]
    assert len({r.name for r in spec.runs}) == 10
    assert '--ball-edges' in spec.runs[-1].argv and spec.runs[-1].argv[-2:] == ('--seed', '2')
    assert spec.thresholds_of('offense') == (0.4,)


def test_the_run_ids_of_a_fixed_spec_have_not_changed():
    # Computed on main at e29053c, when LearnerArgs' choice fields were still plain strings:
    # the enums must leave json.dumps(options), so the digest, as it was (a changed id
    # would make a resumed sweep train every run again).
    spec = build_spec({'seeds': [1, 2], 'grid': [
        {'task': 'offense'},
        {'task': 'ball_to_goal', 'actions': 'even', 'target': 'switch', 'init': 'zero',
         'scenario': 'moving_ball'}]}, 'fixed')
    assert [run.name for run in spec.runs] == [
        'offense-uneven-pulltoy-s1-25a4e37e01', 'offense-uneven-pulltoy-s2-631a4d720a',
        'ball_to_goal-even-zero-s1-b696988651', 'ball_to_goal-even-zero-s2-ed9cc8dcd0']


def test_the_same_settings_give_the_same_run_id_whatever_the_spec_layout():
    one = build_spec({'seeds': [3], 'common': {'task': 'offense'}, 'grid': {'alpha': 0.1}}, 'a')
    two = build_spec({'seeds': [3], 'grid': {'alpha': [0.1], 'task': ['offense']}}, 'b')
    assert one.runs[0].name == two.runs[0].name and one.runs[0].name.startswith('offense-')


@pytest.mark.parametrize('data, message', [
    ({'seeds': [1], 'grid': {'alhpa': [0.1]}}, "unknown setting 'alhpa'"),
    ({'seeds': [1], 'grid': {'alpha': [0.1, 2.0]}}, 'LearnerArgs.alpha must be in [0, 1]'),
    ({'seeds': [1], 'grid': {'task': ['ball', 'goal']}},
     "task: 'goal': argument --task: invalid choice"),
    ({'seeds': [1], 'grid': {'episodes': ['many']}}, "episodes: 'many'"),
    ({'seeds': [1], 'grid': {'ball_edges': [0.1, 0.3]}}, 'a list option takes a list of lists'),
    ({'seeds': [1], 'common': {'ball_edges': 0.1}, 'grid': {}}, 'must be a list of numbers'),
    ({'seeds': [1], 'grid': {'seed': [1, 2]}}, 'list the seeds under the top-level'),
    ({'seeds': [1], 'grid': {'out': 'q.npz'}}, 'the sweep decides where tables go'),
    ({'seeds': [1, 1], 'grid': {}}, 'lists a seed twice'),
    ({'seeds': 'all', 'grid': {}}, "seeds: 'all' must be a count"),
    ({'seeds': [1], 'grid': {}, 'budget': 3}, "unknown key 'budget'"),
    ({'seeds': [1], 'grid': {'task': []}}, 'task: empty list of values'),
    ({'seeds': [1], 'grid': {}, 'thresholds': {'ball': 1.5}}, 'thresholds: ball: [1.5]'),
    ({'grid': {}}, 'a spec needs "seeds" and "grid"'),
    ({'seeds': [1], 'grid': [{'alpha': 0.1}, {'alpha': [0.1]}]}, 'repeats the run'),
])
def test_a_bad_spec_is_refused_naming_the_key_and_the_value(data, message):
    with pytest.raises(ConfigError, match='spec.yaml') as raised:
        build_spec(data, 'spec.yaml')
    assert message in str(raised.value)


def test_the_verb_exits_2_on_a_bad_spec_before_any_run(tmp_path: Path, capsys):
    bad = spec_file(tmp_path, {'task': ['ball'], 'alpha': [3]})
    assert main(['sweep', str(bad), '--out', str(tmp_path / 'out')]) == 2
    assert 'alpha must be in [0, 1], got 3' in capsys.readouterr().out
    assert not (tmp_path / 'out').exists()
    broken = tmp_path / 'broken.yaml'
    broken.write_text('seeds: [1\n')
    assert main(['sweep', str(broken), '--out', str(tmp_path / 'out')]) == 2
    assert 'broken.yaml is not YAML' in capsys.readouterr().out
    assert main(['sweep', str(tmp_path / 'none.yaml'), '--out', str(tmp_path)]) == 2
    assert 'none.yaml: No such file' in capsys.readouterr().out


def test_the_shipped_example_spec_is_2_tasks_by_2_seeds():
    spec = load_spec(Path(__file__).parents[2] / 'config' / 'sweep-example.yaml')
    assert len(spec.runs) == 4
    assert {r.settings['task'] for r in spec.runs} == {'ball', 'offense'}


# -- sweeps on a local Ray --------------------------------------------------------------


def test_a_sweep_writes_one_result_per_run_and_the_table(tmp_path: Path, local_ray, capsys):
    spec = spec_file(tmp_path, {'task': ['ball', 'offense'], 'actions': 'even'})
    out = tmp_path / 'sweep'
    assert main(['sweep', str(spec), '--out', str(out)]) == 0
    records = read_table(out)
    assert [(r['settings']['task'], r['seed']) for r in records] == [
        ('ball', 1), ('ball', 2), ('offense', 1), ('offense', 2)]
    for record in records:
        assert record['status'] == 'done' and record['execution']['attempts'] == 1
        assert record['train_options']['target_success'] is None
        assert record['curve'][0]['episodes'] == 0 and record['episodes'] >= 200
        assert set(record['to_threshold']) == {'0.95' if record['args']['task'] == 'ball'
                                               else '0.4'}
        table, meta = load_table(out / record['table'], LearnerArgs.from_mapping(record['args']))
        assert meta['hyper']['seed'] == record['seed'] and table.shape == (8, 11520)
        assert json.loads((out / 'runs' / record['run'] / 'result.json').read_text()) == record
    assert '4 runs done, 0 already done, 0 failed of 4' in capsys.readouterr().out
    assert main(['sweep', str(spec), '--out', str(out)]) == 0       # resume: nothing to do
    assert '0 runs done, 4 already done' in capsys.readouterr().out
    report = sweep_report(out)
    assert [c['seeds'] for c in report['cells']] == [2, 2]
    assert '| task=offense | 2 |' in (out / 'report.md').read_text()


def kill_workers(targets: dict[str, int], found: dict[str, list[int]], stop: threading.Event):
    """SIGKILL the worker running each target run (ps title ``ray::<run>``), N times."""
    while not stop.is_set() and any(len(found.get(r, [])) < n for r, n in targets.items()):
        for entry in Path('/proc').glob('[0-9]*'):
            try:
                title = (entry / 'cmdline').read_bytes().split(b'\0')[0].decode().strip()
            except (OSError, UnicodeDecodeError):
                continue
            run = title.removeprefix('ray::')
            pid = int(entry.name)
            if run in targets and len(found.setdefault(run, [])) < targets[run] and \
                    pid not in found[run]:
                os.kill(pid, signal.SIGKILL)
                found[run].append(pid)
        time.sleep(0.02)


def test_a_killed_worker_is_retried_once_then_its_run_fails_and_the_others_finish(
        tmp_path: Path, local_ray):
    # The two runs to kill last about 1.5 s: a tiny one (0.3 s) can end between two scans
    # of /proc on a loaded machine, and then no kill happens (a full suite here, once).
    spec = load_spec(spec_file(tmp_path, [{'task': 'ball', 'episodes': 100_000, 'eval_every': 0},
                                          {'task': 'offense'}], seeds=(1, 2)))
    killed_once, killed_twice = spec.runs[0].name, spec.runs[1].name
    assert [run.settings['task'] for run in spec.runs] == ['ball', 'ball', 'offense', 'offense']
    found: dict[str, list[int]] = {}
    stop = threading.Event()
    killer = threading.Thread(target=kill_workers, daemon=True,
                              args=({killed_once: 1, killed_twice: 2}, found, stop))
    killer.start()
    try:
        summary = run_sweep(spec, tmp_path / 'sweep')
    finally:
        stop.set()
        killer.join(5)
    assert len(found[killed_once]) == 1 and len(found[killed_twice]) == 2, found
    records = {r['run']: r for r in read_table(tmp_path / 'sweep')}
    assert summary.exit_code == 1 and summary.failed == [killed_twice] and summary.done == 3
    retried = records[killed_once]
    assert retried['status'] == 'done' and retried['execution']['attempts'] == 2
    assert 'WorkerCrashedError' in retried['execution']['errors'][0]
    assert int(retried['execution']['worker'].rsplit(':', 1)[1]) not in found[killed_once]
    failed = records[killed_twice]
    assert failed['status'] == 'failed' and len(failed['execution']['errors']) == 2
    assert 'WorkerCrashedError' in failed['error']
    assert (tmp_path / 'sweep' / 'runs' / killed_twice / 'error.json').is_file()
    assert all(records[r.name]['status'] == 'done' for r in spec.runs[2:])
    report = sweep_report(tmp_path / 'sweep')
    assert [(c['seeds'], c['failed']) for c in report['cells']] == [(1, 1), (2, 0)]
    again = run_sweep(spec, tmp_path / 'sweep')                 # reruns the failed run only
    assert (again.skipped, again.done, again.failed) == (3, 1, [])
    assert [r['status'] for r in read_table(tmp_path / 'sweep')] == ['done'] * 4


def test_an_interrupted_sweep_resumes_to_the_table_of_an_uninterrupted_one(
        tmp_path: Path, local_ray):
    spec = load_spec(spec_file(tmp_path, {'task': ['ball', 'defense'], 'init': 'zero'},
                               seeds=(4, 5)))
    whole = run_sweep(spec, tmp_path / 'whole')
    assert whole.exit_code == 0

    def interrupt(record):                  # Ctrl-C as soon as the first run is written
        os.kill(os.getpid(), signal.SIGINT)
    # A shell that starts the suite in the background leaves SIGINT ignored, and Python then
    # raises no KeyboardInterrupt: give the signal its usual handler for this run.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        cut = run_sweep(spec, tmp_path / 'cut', on_record=interrupt)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert cut.interrupted and cut.exit_code == 130
    kept = read_table(tmp_path / 'cut')
    assert 1 <= len(kept) < 4 and len(list((tmp_path / 'cut' / 'runs').glob('*/result.json'))) \
        == len(kept)
    resumed = run_sweep(spec, tmp_path / 'cut')
    assert (resumed.skipped, resumed.done) == (len(kept), 4 - len(kept))
    assert deterministic(read_table(tmp_path / 'cut')) == \
        deterministic(read_table(tmp_path / 'whole'))
    for record in read_table(tmp_path / 'whole'):
        first, _ = load_table(tmp_path / 'whole' / record['table'])
        second, _ = load_table(tmp_path / 'cut' / record['table'])
        assert np.array_equal(first, second), record['run']
    assert (tmp_path / 'cut' / TABLE).read_text().count('\n') == 4


def test_another_process_joins_the_running_ray_by_address_and_ships_the_package(
        tmp_path: Path, local_ray):
    address = local_ray.get_runtime_context().gcs_address  # what `ray start --head` prints
    spec = spec_file(tmp_path, {'task': ['ball', 'offense']}, seeds=(1,))
    joined = subprocess.run([sys.executable, '-m', 'pulltoy_ros.tools.cli', 'sweep', str(spec),
                             '--out', str(tmp_path / 'sweep'), '--address', address],
                            capture_output=True, text=True, timeout=300)
    assert joined.returncode == 0, joined.stdout + joined.stderr[-2000:]
    assert [r['status'] for r in read_table(tmp_path / 'sweep')] == ['done', 'done']
