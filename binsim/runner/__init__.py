"""Running methods on BOP datasets and scoring them (``binsim eval``, ``binsim score``, ``binsim prench``).

- :mod:`~binsim.runner.problems` - an image's observation and PRENCH problems; annotate a dataset
- :mod:`~binsim.runner.pair_errors` - the errors of one anchor -> instance pair
- :mod:`~binsim.runner.evaluate` - run methods on every image, write resumable pair records
- :mod:`~binsim.runner.summaries` - per-method figures of a set of records (metrics.json)
- :mod:`~binsim.runner.score_csv` - score a BOP19 results CSV like bop_toolkit
"""
