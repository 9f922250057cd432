"""LowPassFilter: exact first-order response, DC gain 1, -3 dB at the cutoff, vector inputs."""

import math

import numpy as np
import pytest

from coop_control.filters import LowPassFilter, LowPassParams
from coop_control.params import ParameterError


def _steady_amplitude(filt: LowPassFilter, freq_hz: float, seconds: float = 6.0) -> float:
    filt.reset(0.0)
    n = int(seconds / filt.timestep_s)
    t = np.arange(n) * filt.timestep_s
    y = np.array([filt.update(math.sin(2 * math.pi * freq_hz * ti)) for ti in t])
    return float(np.max(np.abs(y[n // 2:])))


def test_dc_gain_is_one():
    f = LowPassFilter(3.18, 0.01)
    f.reset(0.0)
    for _ in range(300):
        y = f.update(2.5)
    assert y == pytest.approx(2.5, abs=1e-9)


def test_step_response_is_exact_first_order():
    f = LowPassFilter(3.18, 0.01)
    f.reset(0.0)
    tau = 1.0 / (2 * math.pi * 3.18)
    for k in range(1, 50):
        assert f.update(1.0) == pytest.approx(1.0 - math.exp(-k * 0.01 / tau), abs=1e-12)


def test_minus_3db_at_cutoff():
    f = LowPassFilter(3.18, 0.01)
    assert _steady_amplitude(f, 3.18) == pytest.approx(1 / math.sqrt(2), rel=0.03)
    assert _steady_amplitude(f, 0.3) > 0.99
    assert _steady_amplitude(f, 30.0) < 0.2


def test_vector_input_and_shape_check():
    f = LowPassFilter(3.18, 0.01, shape=3)
    y = f.update(np.array([1.0, -2.0, 3.0]))          # first sample initialises the state
    np.testing.assert_allclose(y, [1.0, -2.0, 3.0])
    y = f.update(np.zeros(3))
    np.testing.assert_allclose(y, f.alpha * np.array([1.0, -2.0, 3.0]))
    with pytest.raises(ValueError):
        f.update(np.zeros(2))
    g = LowPassFilter(shape=(2, 3))
    g.reset(0.0)
    assert g.update(np.ones((2, 3))).shape == (2, 3)


def test_params():
    assert LowPassParams().cutoff_hz == 3.18
    with pytest.raises(ParameterError, match='cutoff_hz'):
        LowPassParams.from_dict({'cutoff_hz': -1.0})
    with pytest.raises(ParameterError, match='cutof'):
        LowPassParams.from_dict({'cutof': 1.0})
