"""The checks of the classroom exercises, on one shared checking core."""

from . import exercises
from .exercises import *  # noqa: F401,F403

__all__ = [*exercises.__all__]
