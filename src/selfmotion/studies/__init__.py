"""The studies: each runs controllers and returns data; none parses arguments or writes files.

One module per study, each a typed function of a small frozen settings
dataclass returning a result dataclass:

- :mod:`~selfmotion.studies.reproduction`: the paper's Section 5.1 (``selfmotion reproduce``);
- :mod:`~selfmotion.studies.sensitivity`: each documented choice (``selfmotion sensitivity``);
- :mod:`~selfmotion.studies.experiment`: Section 5.2 on the MuJoCo WAM (``selfmotion
  experiment``, ``benchmarks/experiment_table.py``);
- :mod:`~selfmotion.studies.tuning`: uDEAS tuning of z1..z6 (``selfmotion tune``).

``selfmotion.commands`` turns arguments into settings and hands the result to
``selfmotion.report``, which writes the files.
"""
