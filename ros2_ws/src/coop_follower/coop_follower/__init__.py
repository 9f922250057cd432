"""coop_follower: the follower agent node."""
