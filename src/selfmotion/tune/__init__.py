"""Tuning: uDEAS (Kim & Kim 2007), the tuning cost C (33) and its penalty, the
optimisers uDEAS is compared with, and the robustness check of a tuned z."""

__all__: list[str] = []
