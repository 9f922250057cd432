"""Physical and timing constants shared by every component (one place for each)."""

GRAVITY_MPS2 = 9.81
"""Gravitational acceleration (m/s^2), as in the paper's eq. (1)."""

CONTROL_PERIOD_S = 0.01
"""The control period delta (s): 100 Hz, the paper's IS-MPC sampling time and every agent's tick."""

NS_PER_S = 1_000_000_000
"""Nanoseconds per second: stamps and the sim clock are integer nanoseconds."""
