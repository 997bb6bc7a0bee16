"""The task a controller tracks: position, orientation or full pose (docs/tasks.md)."""

__all__: list[str] = []
