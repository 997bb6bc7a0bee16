"""Exceptions raised for invalid input, with messages meant for the user."""

__all__ = ["SelfmotionError"]


class SelfmotionError(ValueError):
    """Invalid configuration or input: the message says what and where."""
