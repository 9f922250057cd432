"""Monte Carlo evaluation: random scenarios within the envelope, each run in lockstep, and a summary.

:func:`random_scenario` draws a scenario mapping (validated by :func:`coop_sim.scenario.parse_scenario`):
object speed up to 0.12 m/s, yaw rate up to 0.15 rad/s, lateral segments, object mass 5-15 kg, wrist
force noise 0-1 N, table or bar. With more carriers (:func:`carrier_layout`: a long table or a stretcher,
the leader at the front, the followers side by side at the ends) the mass range is scaled so that the
most loaded carrier bears what a carrier of the two-robot envelope does, and the yaw rate is bounded so
that the carrier furthest from the object's centre sidesteps no faster than the envelope's lateral speed
(within the leader's reach). :func:`summarize` turns the runs' metrics into the summary;
:func:`run_monte_carlo` draws, runs and summarizes a batch into a directory.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
import subprocess
import sys
import time
from collections.abc import Sequence

import numpy as np

from coop_control.params import Params, require_positive
from coop_sim.metrics import percentiles_ms


@dataclasses.dataclass(frozen=True)
class Envelope(Params):
    """Bounds of the random scenarios."""

    max_speed_mps: float = 0.12
    max_yaw_rate_rps: float = 0.15
    lateral_speed_mps: float = 0.05
    mass_kg: tuple[float, float] = (5.0, 15.0)
    max_force_noise_n: float = 1.0
    segments: tuple[int, int] = (3, 4)
    segment_s: tuple[float, float] = (4.0, 6.0)

    def validate(self) -> None:
        require_positive(self, 'max_speed_mps', 'max_yaw_rate_rps', 'lateral_speed_mps', 'mass_kg', 'segment_s')


CARRIER_OFFSET_M = 0.25      # two carriers at one end stand this far either side of its middle
PIVOT_WINDOW_STEPS = 2       # the far-end followers' pivot turns by Delta theta averaged over a gait cycle


def carrier_layout(carriers: int, kind: str) -> list[dict]:
    """The ``carriers:`` list of ``carriers`` (3 or 4) on a long table or stretcher (``kind``): the leader at the
    front (beside follower_1 with four), two followers side by side at the back.

    The followers at the back turn about the object's middle (``pivot_regular_grasp``, as the bundled n3_long_table
    and n4_stretcher) with Delta theta averaged over a gait cycle (``pivot_window_steps`` 2: the hands' axis sways
    +-0.045 rad with the gait, +-0.06 m of lateral step target through a 1.1 m pivot otherwise). The follower beside
    the leader turns about its own feet, as in the paper: that end moves as the leader's stiff hands do, and a pivot
    there adds a sidestep of about 1.3 m x the object's yaw to what its hands ask (measured, Monte Carlo seed 0 run
    11, a lateral segment on the stretcher that yawed the object by 0.18 rad: with the pivot this follower fell at
    17.0 s, without it the run completed).

    Every follower's hands take the team's share of the pair's horizontal admittance (:func:`team_admittance`)."""
    from coop_sim.objects import OBJECTS

    if carriers not in (3, 4):
        raise ValueError(f'carrier layouts for 3 or 4 carriers, got {carriers}')
    geometry = OBJECTS[kind]
    key = geometry.grasp_key
    far_end = {'pivot_regular_grasp': True, 'pivot_beyond_grasp_m': 0.5 * geometry.length_m,
               'pivot_window_steps': PIVOT_WINDOW_STEPS}

    admittance = team_admittance(carriers - 1)

    def follower(side: str, at_m: float, planner: dict | None = None) -> dict:
        entry = {'role': 'follower', 'grasp': {key: side, 'at': at_m}, 'admittance': dict(admittance)}
        return {**entry, 'planner': dict(planner)} if planner else entry

    back = [follower('back', CARRIER_OFFSET_M, far_end), follower('back', -CARRIER_OFFSET_M, far_end)]
    if carriers == 3:
        return [{'role': 'leader', 'grasp': {key: 'front'}}, *back]
    return [{'role': 'leader', 'grasp': {key: 'front', 'at': -CARRIER_OFFSET_M}}, follower('front', CARRIER_OFFSET_M),
            *back]


def team_admittance(followers: int) -> dict:
    """A follower's admittance (the scenario's ``admittance`` keys) in a team of ``followers``: the paper's
    follower damping and stiffness on x and y of F divided by ``followers`` (z and the masses unchanged).

    The followers hold the object in parallel, so the leader's stiff hands push and pull against the sum of their
    horizontal admittances (Sect. IV, ``C r' + K (r - r_bar) = f``): with the paper's gains on each, N - 1 followers
    take N - 1 times the force to move as one follower of the pair, each feels only its share of the leader's
    pull, and their hands (hence their steps, Sect. V) answer a change of the leader's pace that much later. Divided
    by N - 1, the team presents the pair's admittance to the leader: each follower's hands move as the pair's
    follower's would. Measured, in process (Monte Carlo seed 0 run 7, four carriers on a 28.5 kg stretcher, a
    0.118 m/s curve): with the paper's gains on each follower the leader fell behind its task (0.03 m/s against
    0.118 at 7 s, the object 0.17 m behind) while the followers kept up 0.08-0.10 m/s and then pushed 18-20 N into
    each of its hands; it fell at 8.6 s; with the team's share the run completes."""
    from coop_control.admittance import FOLLOWER_ADMITTANCE

    if followers < 1:
        raise ValueError(f'a team has at least one follower, got {followers}')
    a = FOLLOWER_ADMITTANCE
    horizontal = np.array([1.0 / followers, 1.0 / followers, 1.0])
    return {'mass': list(a.mass_kg), 'damping': (np.array(a.damping_nspm) * horizontal).tolist(),
            'stiffness': (np.array(a.stiffness_npm) * horizontal).tolist()}


def heaviest_share(carriers: list[dict]) -> float:
    """The fraction of the object's weight the most loaded carrier bears: each end (front, back) holds half of a
    symmetric object, shared by the carriers there."""
    ends = [c['grasp'].get('edge') or c['grasp'].get('handle') for c in carriers]
    return max(0.5 / ends.count(e) for e in set(ends))


def random_scenario(rng: np.random.Generator, index: int, envelope: Envelope | None = None,
                    carriers: int = 2) -> dict:
    """One random scenario (a mapping in the scenario-file schema); segment kinds: straight, lateral, curve.
    ``carriers``: 2 (the paper's pair, table or bar) or 3, 4 (:func:`carrier_layout`)."""
    from coop_sim.objects import OBJECTS

    env = envelope or Envelope()
    layout, mass_scale, yaw_rate_rps = None, 1.0, env.max_yaw_rate_rps
    if carriers != 2:
        object_kind = 'long_table' if carriers == 3 else str(rng.choice(['long_table', 'stretcher']))
        layout = carrier_layout(carriers, object_kind)
        mass_scale = 0.5 / heaviest_share(layout)
        geometry = OBJECTS[object_kind]
        reach_m = 0.5 * geometry.length_m + 0.2 + CARRIER_OFFSET_M      # the stance furthest from the centre
        yaw_rate_rps = min(yaw_rate_rps, env.lateral_speed_mps / reach_m)
    n = int(rng.integers(env.segments[0], env.segments[1] + 1))
    t, rows = 0.0, []
    for k in range(n):
        kind = 'straight' if k == 0 else str(rng.choice(['straight', 'lateral', 'curve']))
        vx = float(rng.uniform(0.03, env.max_speed_mps))
        if kind == 'straight':
            row = [t, vx, 0.0, 0.0]
        elif kind == 'lateral':
            row = [t, 0.0, float(rng.choice([-1.0, 1.0])) * env.lateral_speed_mps, 0.0]
        else:
            row = [t, vx, 0.0, float(rng.uniform(-yaw_rate_rps, yaw_rate_rps))]
        rows.append([round(v, 4) for v in row])
        t += float(rng.uniform(*env.segment_s))
    if layout is None:
        obj = {'kind': str(rng.choice(['table', 'bar'])), 'mass': round(float(rng.uniform(*env.mass_kg)), 2)}
    else:
        obj = {'kind': object_kind, 'mass': round(mass_scale * float(rng.uniform(*env.mass_kg)), 2)}
    data = {
        'name': f'mc_{index:03d}',
        'duration': round(t, 2),
        'object': obj,
        'leader': {'kind': 'robot', 'velocity_profile': rows},
        'sensors': {'force_noise_std': round(float(rng.uniform(0.0, env.max_force_noise_n)), 3)},
        'seed': int(rng.integers(0, 2**31 - 1)),
    }
    if layout is not None:
        data['carriers'] = layout
    return data


def success(metrics: dict) -> bool:
    """Completed, nobody fell, the grasp held."""
    return bool(metrics.get('completed') and not any((metrics.get('fallen') or {}).values())
                and metrics.get('grasp_kept'))


def _distribution(values: Sequence[float]) -> dict[str, float] | None:
    v = np.array([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if not len(v):
        return None
    return {'min': float(v.min()), **percentiles_ms(v, ('p50', 'p90', 'max')), 'mean': float(v.mean())}


def summarize(runs: Sequence[dict]) -> dict:
    """``runs``: one dict per run with ``name``, ``scenario`` (mapping) and ``metrics``."""
    ok = [r for r in runs if success(r['metrics'])]
    return {
        'runs': len(runs),
        'successes': len(ok),
        'failures': [{'name': r['name'], 'end_reason': r['metrics'].get('end_reason'),
                      'sim_time_s': r['metrics'].get('sim_time_s')} for r in runs if not success(r['metrics'])],
        'object_path_rmse_m': _distribution([r['metrics'].get('object_path_rmse_m') for r in runs]),
        'follower_velocity_rmse_mps': _distribution([r['metrics'].get('follower_velocity_rmse_mps') for r in runs]),
        'realtime_factor': _distribution([r['metrics'].get('realtime_factor') for r in runs]),
    }


def summary_markdown(summary: dict, runs: Sequence[dict]) -> str:
    """``summary.md``: one table row per run, then the error distributions."""
    lines = [f"# Monte Carlo: {summary['successes']} / {summary['runs']} runs succeeded", '',
             '| run | object | carriers | mass kg | segments (t, vx, vy, wz) | result | sim s | path RMSE m '
             '| vel RMSE m/s |',
             '|---|---|---|---|---|---|---|---|---|']
    for r in runs:
        m, s = r['metrics'], r['scenario']
        segs = '; '.join(f'{row[0]:.0f}: {row[1]:.2f} {row[2]:+.2f} {row[3]:+.2f}'
                         for row in s['leader']['velocity_profile'])
        result = 'ok' if success(m) else m.get('end_reason', '?')
        path = m.get('object_path_rmse_m')
        vel = m.get('follower_velocity_rmse_mps')
        lines.append(f"| {r['name']} | {s['object']['kind']} | {len(s.get('carriers') or [0, 0])} | "
                     f"{s['object']['mass']:.1f} | {segs} | {result} | "
                     f"{m.get('sim_time_s', 0):.1f} | {path if path is None else f'{path:.3f}'} | "
                     f"{vel if vel is None else f'{vel:.3f}'} |")
    for key in ('object_path_rmse_m', 'follower_velocity_rmse_mps'):
        d = summary.get(key)
        if d:
            lines.append('')
            lines.append(f"{key}: p50 {d['p50']:.3f}, p90 {d['p90']:.3f}, max {d['max']:.3f}")
    return '\n'.join(lines) + '\n'


WALL_CLOCK_KEYS = ('wall_time_s', 'realtime_factor', 'realtime_slip_s')   # what differs between identical runs
BATCH_FILE = 'batch.json'          # the batch's draw (seed, runs, envelope, carriers, duration, mode)
RESULT_FILE = 'result.json'        # a finished run: name, scenario, metrics (written last, atomically)
ATTEMPTS_FILE = 'attempts.log'     # one line per start of the run (a resumed batch never starts a finished one)


def _run_ros(runner: pathlib.Path, scenario_path: pathlib.Path, run_dir: pathlib.Path,
             duration_s: float | None, mpc_state: str | None = None) -> dict:
    """One scenario through the three-process ``runner`` (``run_scenario.py``); its ``metrics.json``."""
    cmd = [sys.executable, str(runner), str(scenario_path), '--out', str(run_dir), '--no-record']
    if duration_s is not None:
        cmd += ['--duration', str(duration_s)]
    if mpc_state is not None:
        cmd += ['--mpc-state', mpc_state]
    env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')
    subprocess.run(cmd, env=env, capture_output=True, text=True)
    metrics_path = run_dir / 'metrics.json'
    return json.loads(metrics_path.read_text()) if metrics_path.exists() else {'end_reason': 'no metrics'}


def write_atomic(path: pathlib.Path, text: str) -> None:
    """``text`` into ``path`` through a temporary file and a rename: a reader sees all of it or nothing."""
    tmp = path.with_name(f'.{path.name}.{os.getpid()}.tmp')
    tmp.write_text(text)
    os.replace(tmp, path)


def run_one(run_dir: str, duration_s: float | None = None, ros_runner: str | None = None,
            mpc_state: str | None = None) -> dict:
    """Run the scenario in ``run_dir/scenario.yaml`` (a worker's task: plain arguments, importable by name) with
    every robot agent's ``mpc_state`` (None: their default); writes ``run_dir/result.json`` when it finishes and
    returns it."""
    import yaml

    from coop_sim.inprocess import run_inprocess
    from coop_sim.scenario import parse_scenario

    run_dir_path = pathlib.Path(run_dir)
    path = run_dir_path / 'scenario.yaml'
    data = yaml.safe_load(path.read_text())
    with open(run_dir_path / ATTEMPTS_FILE, 'a') as f:
        f.write(f'{time.time():.3f} pid {os.getpid()}\n')
    if ros_runner is not None:
        metrics = _run_ros(pathlib.Path(ros_runner), path, run_dir_path, duration_s, mpc_state)
    else:
        metrics = run_inprocess(parse_scenario(data, str(path)), duration_s, out=run_dir_path, mpc_state=mpc_state)
    result = {'name': data['name'], 'scenario': data, 'metrics': metrics}
    from coop_sim.episode import json_safe

    write_atomic(run_dir_path / RESULT_FILE, json.dumps(json_safe(result), indent=1))
    return result


def plan_batch(out: pathlib.Path, runs: int, seed: int = 0, envelope: Envelope | None = None,
               duration_s: float | None = None, ros: bool = False, carriers: Sequence[int] = (2,),
               mpc_state: str | None = None, leader_feel: bool = False) -> dict:
    """Draw the batch's scenarios (in order, from one generator seeded ``seed``: what a serial run draws) into
    ``out/run_NNN/scenario.yaml``, and the batch's description (with the agents' ``mpc_state``, None: their
    default) into ``out/batch.json``; returns it. ``leader_feel``: every scenario's robot leader feels its
    followers (``leader.feel.enabled``, :mod:`coop_control.follower_feel`; the draws are the same either way)."""
    import yaml

    out.mkdir(parents=True, exist_ok=True)
    envelope = envelope or Envelope()
    rng = np.random.default_rng(seed)
    for i in range(runs):
        data = random_scenario(rng, i, envelope, carriers[i % len(carriers)])
        if leader_feel:
            data['leader']['feel'] = {'enabled': True}
        run_dir = out / f'run_{i:03d}'
        run_dir.mkdir(exist_ok=True)
        write_atomic(run_dir / 'scenario.yaml', yaml.safe_dump(data, sort_keys=False))
    batch = {'runs': runs, 'seed': seed, 'duration_s': duration_s, 'mode': 'ros' if ros else 'inprocess',
             'envelope': dataclasses.asdict(envelope), 'carriers': list(carriers), 'mpc_state': mpc_state,
             'leader_feel': leader_feel}
    write_atomic(out / BATCH_FILE, json.dumps(batch, indent=1))
    return batch


def load_batch(out: pathlib.Path) -> dict:
    """The batch described in ``out/batch.json`` (``--resume``); a clear error when there is none."""
    path = out / BATCH_FILE
    if not path.exists():
        raise FileNotFoundError(f'{out}: no {BATCH_FILE} (not a Monte Carlo batch directory)')
    return json.loads(path.read_text())


def finished_runs(out: pathlib.Path, runs: int) -> dict[int, dict]:
    """Run index -> its result, for every run of the batch that finished (``result.json`` written)."""
    done = {}
    for i in range(runs):
        path = out / f'run_{i:03d}' / RESULT_FILE
        if path.exists():
            done[i] = json.loads(path.read_text())
    return done


def write_summary(out: pathlib.Path, batch: dict) -> dict:
    """``summary.json`` and ``summary.md`` rebuilt from the finished runs' ``result.json``; returns the summary."""
    results = [r for _, r in sorted(finished_runs(out, batch['runs']).items())]
    summary = summarize(results)
    summary['planned_runs'] = batch['runs']
    summary['seed'] = batch['seed']
    summary['mode'] = batch['mode']
    env = batch['envelope']
    summary['envelope'] = {'mass_kg': list(env['mass_kg']), 'max_speed_mps': env['max_speed_mps'],
                           'max_yaw_rate_rps': env['max_yaw_rate_rps']}
    summary['carriers'] = list(batch['carriers'])
    summary['mpc_state'] = batch.get('mpc_state')
    summary['leader_feel'] = bool(batch.get('leader_feel', False))
    write_atomic(out / 'summary.json', json.dumps(summary, indent=2))
    write_atomic(out / 'summary.md', summary_markdown(summary, results))
    return summary


def default_workers() -> int:
    """The cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, 'sched_getaffinity') else (os.cpu_count() or 1)


def _report(i: int, result: dict, done: int, todo: int, wall0: float) -> None:
    m = result['metrics']
    print(f'[{done}/{todo}] run_{i:03d} {result["name"]}: {"ok" if success(m) else m.get("end_reason")} '
          f'({m.get("sim_time_s", 0):.1f} s sim, {time.monotonic() - wall0:.0f} s wall so far)',
          file=sys.stderr, flush=True)


def execute_batch(out: pathlib.Path, batch: dict, workers: int = 1, scheduler: str | None = None,
                  ros_runner: pathlib.Path | None = None) -> dict:
    """Run every run of ``batch`` in ``out`` that has not finished: serially (``workers`` 1), in ``workers``
    processes of this machine, or on the Dask cluster at ``scheduler``; each run's ``result.json`` is written as
    it finishes, then the summary is rebuilt from them all. Returns the summary."""
    done = finished_runs(out, batch['runs'])
    todo = [i for i in range(batch['runs']) if i not in done]
    duration_s = batch['duration_s']
    runner = str(ros_runner) if ros_runner is not None else None
    if batch['mode'] == 'ros' and runner is None:
        raise ValueError('a batch of ROS runs needs the run_scenario.py runner')
    wall0 = time.monotonic()
    if done:
        print(f'monte_carlo: {len(done)} of {batch["runs"]} runs already finished; running {len(todo)}',
              file=sys.stderr, flush=True)
    args = {i: (str(out.resolve() / f'run_{i:03d}'), duration_s, runner, batch.get('mpc_state')) for i in todo}
    if scheduler is not None:
        _execute_dask(scheduler, args, wall0)
    elif workers <= 1:
        for n, i in enumerate(todo, 1):
            _report(i, run_one(*args[i]), n, len(todo), wall0)
    else:
        import concurrent.futures
        import multiprocessing

        # spawn: each worker a fresh interpreter (no MuJoCo or solver state inherited through fork)
        with concurrent.futures.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context('spawn')) as pool:
            futures = {pool.submit(run_one, *args[i]): i for i in todo}
            try:
                for n, f in enumerate(concurrent.futures.as_completed(futures), 1):
                    _report(futures[f], f.result(), n, len(todo), wall0)
            except concurrent.futures.process.BrokenProcessPool as exc:
                write_summary(out, batch)
                raise BatchInterrupted(f'a worker process died ({exc}); the finished runs are kept: '
                                       f'continue with --resume {out}') from exc
    return write_summary(out, batch)


class BatchInterrupted(RuntimeError):
    """The batch stopped before every run finished (a worker died); ``--resume`` continues it."""


def _execute_dask(scheduler: str, args: dict[int, tuple], wall0: float) -> None:
    """The runs as tasks on the Dask distributed cluster at ``scheduler`` (its workers run this workspace's
    environment); a task whose worker dies is run again by the scheduler elsewhere."""
    try:
        from distributed import Client, as_completed
    except ImportError as exc:
        raise RuntimeError('--scheduler needs the optional cluster extra: pip install -r requirements-cluster.txt') \
            from exc
    with Client(scheduler, timeout='30s') as client:
        futures = {client.submit(run_one, *a, key=f'coop-mc-{pathlib.Path(a[0]).parent.name}-{i:03d}', pure=False): i
                   for i, a in args.items()}
        for n, f in enumerate(as_completed(futures), 1):
            _report(futures[f], f.result(), n, len(args), wall0)


def run_monte_carlo(out: pathlib.Path, runs: int, seed: int = 0, envelope: Envelope | None = None,
                    duration_s: float | None = None, ros_runner: pathlib.Path | None = None,
                    carriers: Sequence[int] = (2,), workers: int = 1, scheduler: str | None = None,
                    mpc_state: str | None = None, leader_feel: bool = False) -> dict:
    """``runs`` random scenarios drawn with ``seed``, each run to ``out/run_NNN/`` (``scenario.yaml``, metrics,
    ``result.json``), then ``out/summary.json`` and ``out/summary.md``; returns the summary. Run i has
    ``carriers[i % len]`` carriers.

    Runs use the one-process lockstep runner; with ``ros_runner`` (the ``run_scenario.py`` script) each
    runs as three ROS processes instead. ``duration_s`` cuts every run; ``mpc_state``: every robot agent's
    :attr:`~coop_control.agent.AgentParams.mpc_state` (None: their default); ``leader_feel``: see
    :func:`plan_batch`. ``workers``, ``scheduler``: see
    :func:`execute_batch`; the results do not depend on them (each run is seeded by its own scenario).
    """
    out = pathlib.Path(out)
    batch = plan_batch(out, runs, seed, envelope, duration_s, ros_runner is not None, carriers, mpc_state,
                       leader_feel)
    return execute_batch(out, batch, workers, scheduler, ros_runner)


def resume_monte_carlo(out: pathlib.Path, workers: int = 1, scheduler: str | None = None,
                       ros_runner: pathlib.Path | None = None) -> dict:
    """Continue the batch in ``out``: the runs without a ``result.json`` only; returns the full summary."""
    out = pathlib.Path(out)
    return execute_batch(out, load_batch(out), workers, scheduler, ros_runner)
