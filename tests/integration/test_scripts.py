"""Every user-facing script: --help works, and bad arguments or input files give a message and exit 2, no traceback."""

from __future__ import annotations

import subprocess

import pytest
from conftest import REPO_ROOT

SCRIPTS = ('run_scenario.sh', 'run_inprocess.sh', 'run_all_scenarios.sh', 'walk.sh', 'bench.sh', 'plot_run.sh',
           'render.sh', 'monte_carlo.sh', 'record.sh', 'replay.sh', 'teleop.sh', 'push_sweep.sh',
           'heaviest_table.sh', 'link_grid.sh', 'tv_lip_compare.sh', 'leader_feel_compare.sh')


def _run(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([str(REPO_ROOT / 'scripts' / args[0]), *args[1:]], capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL)


@pytest.mark.parametrize('script', SCRIPTS)
def test_help(script):
    result = _run(script, '--help')
    assert result.returncode == 0, result.stderr[-1000:]
    assert 'usage' in (result.stdout + result.stderr).lower() or script.removesuffix('.sh') in result.stdout


@pytest.mark.parametrize('args', [
    ('run_scenario.sh', 'no_such_scenario', '--out', '/tmp/coop_bad_args'),
    ('run_scenario.sh', 's1', '--out', '/tmp/coop_bad_args', '--duration', '-3'),
    ('run_scenario.sh', 's1'),
    ('run_scenario.sh', 's1', '--out', '/tmp/coop_bad_args', '--live', '--no-record'),
    ('run_scenario.sh', 's1', '--out', '/tmp/coop_bad_args', '--live', '--live-port', '70000'),
    ('record.sh', '/tmp/coop_bad_args.mcap', '--scene', 'no_such_scenario'),
    ('run_inprocess.sh', 'no_such_scenario'),
    ('leader_feel_compare.sh', '--cases', 'meteor'),
    ('leader_feel_compare.sh', '--summarise', '--out', '/tmp/coop_bad_args/no_traces'),
    ('run_inprocess.sh', 's1', '--follower-params', '/nonexistent/params.yaml'),
    ('walk.sh', '--pattern', 'moonwalk', '--out', '/tmp/coop_bad_args'),
    ('bench.sh', '--ticks', '1'),
    ('plot_run.sh', '/nonexistent/run.mcap', '--out', '/tmp/coop_bad_args'),
    ('render.sh', '/nonexistent/run.mcap', '--out', '/tmp/coop_bad_args/run.mp4'),
    ('render.sh', '/nonexistent/run.mcap', '--out', '/tmp/coop_bad_args/run.mp4', '--size', '641x360'),
    ('run_scenario.sh', 's1', '--out', '/tmp/coop_bad_args', '--video-size', '640'),
    ('run_inprocess.sh', 's1', '--video'),
    ('monte_carlo.sh', '--runs', '-2', '--out', '/tmp/coop_bad_args'),
    ('push_sweep.sh', '--scenario', 'h1', '--agent', 'leader'),
    ('push_sweep.sh', '--agent', 'nobody'),
    ('heaviest_table.sh', '--step', '-1'),
    ('tv_lip_compare.sh', '--cases', 'meteor'),
    ('tv_lip_compare.sh', '--duration', '-1'),
    ('heaviest_table.sh', '--scenario', 'no_such_scenario'),
    ('walk.sh', '--mpc-state', 'psychic', '--out', '/tmp/coop_bad_args'),
    ('run_scenario.sh', 's1', '--out', '/tmp/coop_bad_args', '--link', 'follower:fast'),
    ('run_scenario.sh', 's1', '--out', '/tmp/coop_bad_args', '--link', 'nobody:5:1:1'),
    ('run_scenario.sh', 's1', '--out', '/tmp/coop_bad_args', '--hosts', '--live'),
    ('run_inprocess.sh', 's1', '--link', 'follower:5:9:1'),
    ('link_grid.sh', '--out', '/tmp/coop_bad_args', '--loss', '0,150'),
    ('link_grid.sh', '--out', '/tmp/coop_bad_args', '--agent', 'nobody'),
    ('link_grid.sh', '--out', '/tmp/coop_bad_args', '--latency', 'x'),
    ('monte_carlo.sh', '--resume', '/nonexistent/batch'),
    ('monte_carlo.sh', '--runs', '2', '--out', '/tmp/coop_bad_args', '--workers', '2', '--scheduler', 'tcp://x:1'),
])
def test_bad_arguments_exit_2_with_a_message(args):
    result = _run(*args)
    assert result.returncode == 2, (result.stdout[-500:], result.stderr[-1500:])
    assert result.stderr.strip() and 'Traceback' not in result.stderr


def test_a_scenario_file_with_a_wrong_key_is_named(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('name: bad\nduration: 5\nleader: {kind: robot, velocity_profile: [[0, 0.05, 0, 0]], sped: 1}\n')
    for script in ('run_scenario.sh', 'run_inprocess.sh'):
        extra = ('--out', str(tmp_path / 'out')) if script == 'run_scenario.sh' else ()
        result = _run(script, str(bad), *extra)
        assert result.returncode == 2 and 'leader.sped' in result.stderr, result.stderr[-1000:]


def test_render_rejects_an_unreadable_file_and_a_recording_without_its_scenario(tmp_path):
    from coop_ros.mcap_io import RecordingWriter

    garbage = tmp_path / 'garbage.mcap'
    garbage.write_bytes(b'not an mcap file at all')
    result = _run('render.sh', str(garbage), '--out', str(tmp_path / 'x.mp4'))
    assert result.returncode == 2 and 'Traceback' not in result.stderr
    assert result.stderr.strip().splitlines() == [f'render: {garbage}: MCAP read failed at byte offset 0 of 23: '
                                                  'bad magic bytes (not an MCAP file, or truncated)']
    bare = tmp_path / 'bare.mcap'
    RecordingWriter(bare).close()
    result = _run('render.sh', str(bare), '--out', str(tmp_path / 'x.mp4'))
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
    assert 'scenario.yaml' in result.stderr and '--scenario' in result.stderr
    result = _run('render.sh', str(bare), '--out', str(tmp_path / 'x.mp4'), '--scenario', 's1')
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
    assert 'no messages on' in result.stderr and '/object/pose' in result.stderr
    assert not (tmp_path / 'x.mp4').exists()
