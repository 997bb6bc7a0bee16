"""The benchmark: every registered controller on many seeded scenarios, in parallel."""

__all__: list[str] = []
