"""The benchmark: every registered controller on many seeded scenarios, in parallel."""
