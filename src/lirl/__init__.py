"""lirl: learning coverage paths in unknown environments.

Importing the package registers the Gymnasium ids ``lirl/Office-v0``,
``lirl/Warehouse-v0``, ``lirl/Outdoor-v0``, ``lirl/MapFile-v0`` and ``lirl/Coverage-v0``
(any world, from ``config=EnvConfig`` or its dict).
"""

from lirl.world.registration import register_envs

__version__ = "0.1.0"

register_envs()
