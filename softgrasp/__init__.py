"""softgrasp: vision-guided pre- and post-grasp object localization for soft hands, in simulation."""

__version__ = "0.17.0"
