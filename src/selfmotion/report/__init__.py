"""Reports read logs and write figures and tables; nothing here runs a controller."""

__all__: list[str] = []
