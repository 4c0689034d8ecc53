"""What an engine result means against a standard: limits and alarm levels (API RP 16Q),
the watch circle and tension advice, drift-off, fatigue (DNV-RP-C203 S-N curves, rainflow)
and VIV screening. Stateless; no ROS, no files."""
