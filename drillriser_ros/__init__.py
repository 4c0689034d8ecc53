"""Digital twin of a deep-water drilling riser, packaged for ROS 2 (ament_python)."""

__version__ = "0.1.0"
