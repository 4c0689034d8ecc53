"""The stateful live logic that the node and the replay share (no rclpy): the safety monitor
(a table of checks), the fatigue and VIV monitors, the watch-circle manager and its worker
process, the input store and its validation, health and lag, the engine runner thread, the
parameter schema and the diagnostics updater."""
