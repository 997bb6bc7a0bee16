"""Lazy import of casadi, so the core install does not need it."""

from __future__ import annotations

from typing import Any

from selfmotion.core.errors import SelfmotionError

__all__ = ["require_casadi"]


def require_casadi() -> Any:
    """The casadi module, or a SelfmotionError saying how to install it."""
    try:
        import casadi
    except ImportError:
        raise SelfmotionError(
            "the feasibility oracle needs casadi (with IPOPT): "
            "pip install 'selfmotion[feasibility]'"
        ) from None
    return casadi
