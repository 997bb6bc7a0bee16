"""Exceptions raised for invalid input, with messages meant for the user."""


class SelfmotionError(ValueError):
    """Invalid configuration or input: the message says what and where."""
