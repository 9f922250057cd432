"""The push sweep's trials and search: a G1 walking alone survives no push and falls under a violent one, and a
push lasts as long as asked; the bisection brackets a survival threshold to its resolution; a mode counts the push
survived in both directions."""

from __future__ import annotations

from coop_sim import push_sweep


def test_walking_alone_survives_no_push_and_falls_under_a_violent_one():
    assert push_sweep.survives_walking('reference', 0.0, 1.0, 0.8)
    assert not push_sweep.survives_walking('reference', 600.0, 1.0, 0.8, direction=-1.0)


def test_a_push_lasts_as_long_as_asked():
    """20 N towards +y on a G1 walking alone (the closed loop): over the default 0.2 s it stays up; held for 2 s
    the same force fells it."""
    assert push_sweep.survives_walking('observer', 20.0, 1.0, 2.5)
    assert not push_sweep.survives_walking('observer', 20.0, 1.0, 2.5, push_duration_s=2.0)


def test_largest_push_brackets_a_threshold_to_the_resolution():
    tried = []

    def trial(force_n):
        tried.append(force_n)
        return force_n <= 37.3

    found = push_sweep.largest_push('threshold', trial, 160.0)
    assert 37.3 - push_sweep.RESOLUTION_N <= found <= 37.3
    assert tried[0] == 160.0
    assert push_sweep.largest_push('always', lambda f: True, 50.0) == 50.0


def test_a_mode_counts_the_push_survived_both_ways_and_prints_its_ratio(capsys):
    reference = push_sweep.mode_result({'+y': 40.0, '-y': 30.0}, {'+y': 50.0, '-y': 60.0})
    observer = push_sweep.mode_result({'+y': 90.0, '-y': 75.0}, {})
    assert (reference['carrying_n'], reference['walking_n']) == (30.0, 50.0)
    assert (observer['carrying_n'], observer['walking_n']) == (75.0, None)
    push_sweep.print_side_by_side({'reference': reference, 'observer': observer})
    lines = capsys.readouterr().out.splitlines()
    assert 'x1.00' in lines[0] and 'x2.50' in lines[1] and 'walking_n' not in lines[1]
