"""The bottom layer: errors, status codes, input validation, linear algebra, the
pseudo-inverse (6), atomic output files and the engines that run batches of jobs.
"""

__all__: list[str] = []
