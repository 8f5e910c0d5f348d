"""Studies (sweeps): a sweep file expanded into points, run, aggregated, reported, compared.

- :mod:`~binsim.study.key_paths` - dotted scenario key paths of sweep files
- :mod:`~binsim.study.method_specs` - the sweep's methods (built once at load) and its gain pair
- :mod:`~binsim.study.spec` - load and validate a sweep file into points
- :mod:`~binsim.study.run` - generate and evaluate every point
- :mod:`~binsim.study.aggregate` - AR intervals, pooled figures, the gain and its trend
- :mod:`~binsim.study.regression` - compare a run with a baseline
- :mod:`~binsim.study.qualitative_data` - silhouettes and triplet matches behind the figures
- :mod:`~binsim.study.outputs` - write results, plots, figures and the HTML report
"""
