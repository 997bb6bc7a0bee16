"""The studies: each runs controllers and returns data; none parses arguments or writes files.

One module per study, each a typed function of a small frozen settings
dataclass returning a result dataclass:

- :mod:`~selfmotion.studies.reproduction`: the paper's Section 5.1 (``selfmotion reproduce``);
- :mod:`~selfmotion.studies.sensitivity`: each documented choice (``selfmotion sensitivity``);
- :mod:`~selfmotion.studies.experiment`: Section 5.2 on the MuJoCo WAM (``selfmotion
  experiment``);
- :mod:`~selfmotion.studies.tuning`: uDEAS tuning of z1..z6 (``selfmotion tune``).

The tables docs/ quotes, each re-made by ``selfmotion tables ACTION``
(:mod:`selfmotion.commands.tables`; the Markdown in :mod:`selfmotion.report`):

- :mod:`~selfmotion.studies.results_tables` (``results``): docs/benchmark.md's
  ceiling, methods, lookahead and runtimes tables, docs/feasibility.md's oracle
  table; :mod:`~selfmotion.studies.catalogue`: which docs/results folders make
  which set; :mod:`~selfmotion.studies.folders`: reading those folders;
  :mod:`~selfmotion.studies.lookahead_events` (``events``): the planner's log;
- :mod:`~selfmotion.studies.obstacle_table` (``obstacle``): docs/obstacles.md
  section 10; :mod:`~selfmotion.studies.obstacle_gain` (``obstacle-gain``): its
  section 9, the choice of k_clear;
- :mod:`~selfmotion.studies.fuzzy_limits_table` (``fuzzy-limits``) and
  :mod:`~selfmotion.studies.fuzzy_limits_hand` (``fuzzy-limits-benchmark``):
  docs/fuzzy.md's test-seed table;
- :mod:`~selfmotion.studies.experiment_cases` and
  :mod:`~selfmotion.studies.experiment_table` (``experiment``): docs/experiment.md;
- :mod:`~selfmotion.studies.lookahead_recheck` (``lookahead-recheck``): the
  ``lookahead_recheck.md`` tables of docs/results/.

``selfmotion.commands`` turns arguments into settings and hands the result to
``selfmotion.report``, which writes the files.
"""

__all__: list[str] = []
