"""The live view: a Foxglove WebSocket server (foxglove-sdk) relaying a run's topics as they are recorded.

Each topic is a channel with the same ``ros2msg`` schema and ``cdr`` encoding as in ``run.mcap``
(:mod:`coop_ros.mcap_io`), and each message goes out as the same bytes with its sim-time log time, so
Foxglove shows a live run exactly as it shows the recording, with the same layout
(``docs/foxglove_layout.json``): the 3D panel on ``/scene``, plots of velocities and wrist forces.
Messages go only to clients subscribed to their channel. The server has a ``foxglove.Context`` of its
own (nothing else in the process logs into it) and listens on localhost unless told otherwise.
"""

from __future__ import annotations

DEFAULT_HOST = '127.0.0.1'
DEFAULT_PORT = 8765
SERVER_NAME = 'coop-transport'


class LiveViewError(RuntimeError):
    """The server could not start (port in use, bad address)."""


class LiveView:
    """A running Foxglove WebSocket server; ``add_topic`` then ``log`` each message; ``close`` at the end."""

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT):
        import foxglove

        self._foxglove = foxglove
        self.context = foxglove.Context()
        try:
            self.server = foxglove.start_server(name=SERVER_NAME, host=host, port=port, context=self.context)
        except Exception as exc:    # the SDK raises its own error type for a failed bind
            raise LiveViewError(f'cannot serve the live view on {host}:{port}: {exc}') from exc
        self.host, self.port = host, self.server.port
        self._channels: dict[str, object] = {}

    @property
    def url(self) -> str:
        return f'ws://{self.host}:{self.port}'

    def add_topic(self, topic: str, type_name: str, definition: str | None = None) -> None:
        """Advertise ``topic`` (a ROS message type; its schema from the installed .msg files unless given)."""
        from coop_ros import mcap_io

        if topic in self._channels:
            return
        type_name = mcap_io.normalize_type_name(type_name)
        text = definition if definition is not None else mcap_io.message_definition(type_name)
        schema = self._foxglove.Schema(name=type_name, encoding=mcap_io.SCHEMA_ENCODING, data=text.encode('utf-8'))
        self._channels[topic] = self._foxglove.Channel(topic, schema=schema, message_encoding=mcap_io.MESSAGE_ENCODING,
                                                       context=self.context)

    def log(self, topic: str, data: bytes, log_time_ns: int) -> None:
        """Send one message (CDR bytes) to the clients subscribed to ``topic``."""
        channel = self._channels.get(topic)
        if channel is not None:
            channel.log(data, log_time=int(log_time_ns))

    def close(self) -> None:
        """Stop the server (idempotent)."""
        if self.server is not None:
            self.server.stop()
            self.server = None
