"""Digital twin of a deep-water drilling riser, packaged for ROS 2 (ament_python)."""

from . import kernel_cache

__version__ = "0.1.0"

#: The numba cache directory of the engine's present sources (``kernel_cache``).
KERNEL_CACHE = kernel_cache.configure()
