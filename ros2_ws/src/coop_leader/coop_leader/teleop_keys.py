"""Keyboard teleoperation logic, ROS-free: the teleop_twist_keyboard key map, speed scaling and
key-repeat based release detection.

A terminal reports no key releases, only the auto-repeated characters of a held key. A command
therefore stays active while characters keep coming and falls back to zero once no key has been
seen for ``key_timeout_s``. The timeout must exceed the terminal's initial auto-repeat delay
(typically 0.25-0.5 s), or a held key would stutter.
"""

from __future__ import annotations

from dataclasses import dataclass

from coop_control.params import ParameterError, Params, require_non_negative, require_positive

# key -> (x, y, z, yaw) direction, as in ROS teleop_twist_keyboard
MOVE_BINDINGS: dict[str, tuple[int, int, int, int]] = {
    'i': (1, 0, 0, 0), 'o': (1, 0, 0, -1), 'j': (0, 0, 0, 1), 'l': (0, 0, 0, -1),
    'u': (1, 0, 0, 1), ',': (-1, 0, 0, 0), '.': (-1, 0, 0, 1), 'm': (-1, 0, 0, -1),
    'O': (1, -1, 0, 0), 'I': (1, 0, 0, 0), 'J': (0, 1, 0, 0), 'L': (0, -1, 0, 0),
    'U': (1, 1, 0, 0), '<': (-1, 0, 0, 0), '>': (-1, -1, 0, 0), 'M': (-1, 1, 0, 0),
    't': (0, 0, 1, 0), 'b': (0, 0, -1, 0),
}
# key -> (linear factor, angular factor)
SPEED_BINDINGS: dict[str, tuple[float, float]] = {
    'q': (1.1, 1.1), 'z': (0.9, 0.9), 'w': (1.1, 1.0), 'x': (0.9, 1.0), 'e': (1.0, 1.1), 'c': (1.0, 0.9),
}
STOP_KEYS = frozenset('k ')
QUIT_KEYS = frozenset('\x03\x04')  # Ctrl-C, Ctrl-D (raw mode delivers them as characters)

HELP = """\
Reading from the keyboard and publishing geometry_msgs/Twist to {topic}
---------------------------
Moving around:
   u    i    o
   j    k    l
   m    ,    .

For holonomic mode (strafing), hold down the shift key:
---------------------------
   U    I    O
   J    K    L
   M    <    >

t : up (+z)          b : down (-z)
k, space (or any other key) : stop
q/z : increase/decrease max speeds by 10%
w/x : increase/decrease only linear speed by 10%
e/c : increase/decrease only angular speed by 10%
A held key keeps moving; {timeout:.2f} s after the last key the command returns to zero.

CTRL-C to quit
"""


@dataclass(frozen=True)
class TwistCommand:
    """Velocity command: m/s for the linear part, rad/s for the yaw rate."""

    linear_x: float = 0.0
    linear_y: float = 0.0
    linear_z: float = 0.0
    angular_z: float = 0.0


ZERO = TwistCommand()


@dataclass(frozen=True)
class TeleopParams(Params):
    """Speeds of the keyboard teleop; the defaults suit carrying an object at walking pace, not a mobile base
    (teleop_twist_keyboard's 0.5 m/s, 1.0 rad/s). ``key_timeout_s`` 0: a key never times out."""

    speed_mps: float = 0.1
    turn_radps: float = 0.15
    key_timeout_s: float = 0.5
    max_speed_mps: float = 0.3
    max_turn_radps: float = 0.5

    def validate(self) -> None:
        require_positive(self, 'speed_mps', 'turn_radps', 'max_speed_mps', 'max_turn_radps')
        require_non_negative(self, 'key_timeout_s')
        if self.speed_mps > self.max_speed_mps or self.turn_radps > self.max_turn_radps:
            raise ParameterError('speed_mps', 'speed/turn must not exceed max_speed/max_turn')


@dataclass(frozen=True)
class KeyResult:
    """What one key did: ``kind`` is move | speed | stop | quit."""

    kind: str
    key: str


class TeleopState:
    """Current direction and speeds; ``press`` applies a key, ``command`` gives the Twist now."""

    def __init__(self, params: TeleopParams) -> None:
        self.params = params
        self.speed = params.speed_mps
        self.turn = params.turn_radps
        self.direction: tuple[int, int, int, int] = (0, 0, 0, 0)
        self.last_key_s: float | None = None

    def press(self, key: str, now_s: float) -> KeyResult:
        """Apply one key pressed (or auto-repeated) at ``now_s`` (monotonic seconds)."""
        self.last_key_s = now_s
        if key in QUIT_KEYS:
            self.direction = (0, 0, 0, 0)
            return KeyResult('quit', key)
        if key in MOVE_BINDINGS:
            self.direction = MOVE_BINDINGS[key]
            return KeyResult('move', key)
        if key in SPEED_BINDINGS:
            fs, ft = SPEED_BINDINGS[key]
            self.speed = min(self.speed * fs, self.params.max_speed_mps)
            self.turn = min(self.turn * ft, self.params.max_turn_radps)
            return KeyResult('speed', key)
        self.direction = (0, 0, 0, 0)  # k, space and any other key stop, as in teleop_twist_keyboard
        return KeyResult('stop', key)

    def timed_out(self, now_s: float) -> bool:
        """True once no key has been seen for longer than the key timeout."""
        timeout = self.params.key_timeout_s
        return bool(timeout) and (self.last_key_s is None or now_s - self.last_key_s > timeout)

    def command(self, now_s: float) -> TwistCommand:
        """The command at ``now_s``; a timed-out key releases the direction to zero."""
        if self.direction != (0, 0, 0, 0) and self.timed_out(now_s):
            self.direction = (0, 0, 0, 0)
        x, y, z, th = self.direction
        if not (x or y or z or th):
            return ZERO
        return TwistCommand(x * self.speed, y * self.speed, z * self.speed, th * self.turn)

    def release_deadline(self) -> float | None:
        """Monotonic time at which an active direction times out (None if none pending)."""
        if self.direction == (0, 0, 0, 0) or not self.params.key_timeout_s or self.last_key_s is None:
            return None
        return self.last_key_s + self.params.key_timeout_s

    def status(self) -> str:
        return f'currently:\tspeed {self.speed:.3f} m/s\tturn {self.turn:.3f} rad/s'
