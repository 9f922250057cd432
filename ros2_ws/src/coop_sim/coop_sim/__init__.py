"""coop_sim: MuJoCo world, scenarios, simulator node, metrics, MCAP record and replay."""
