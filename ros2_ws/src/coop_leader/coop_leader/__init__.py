"""coop_leader: the leader agent node and keyboard teleoperation."""
