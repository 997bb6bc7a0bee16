"""selfmotion: redundancy resolution for robot manipulators.

The first system is the fuzzy weighted subtask controller of Yoo, Jung, Jang
and Won, "Fuzzy weighted subtask controller for redundant manipulator",
Robotica (2014). Equation numbers in docstrings refer to that paper.
"""

from selfmotion.core.errors import SelfmotionError

__all__ = ["SelfmotionError"]
__version__ = "0.1.0"
