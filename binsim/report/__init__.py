"""Reports (drawing only): tables and their renderers, plots, qualitative figures, HTML.

- :mod:`~binsim.report.table` - one table builder, Markdown / HTML / CSV renderers
- :mod:`~binsim.report.summary_table` - an evaluation's summary table (``binsim eval``'s summary.md)
- :mod:`~binsim.report.study_tables` - a study's per-point tables, results.md and results.csv
- :mod:`~binsim.report.gain_table` - the gain table (per point: instances, visibility, gain)
- :mod:`~binsim.report.figures` - headless pyplot, ``save_figure``, ``write_png``
- :mod:`~binsim.report.plots` - a study's plots
- :mod:`~binsim.report.qualitative` - pose contours and triplet correspondences
- :mod:`~binsim.report.html` - the self-contained HTML report
"""
