"""Reports (drawing only): tables and their renderers, plots, qualitative figures, HTML.

- :mod:`~binsim.report.table` - one table builder, Markdown / HTML / CSV renderers
- :mod:`~binsim.report.summary_table` - an evaluation's summary table (``binsim eval``'s summary.md)
- :mod:`~binsim.report.study_tables` - a study's per-point tables, results.md and results.csv
- :mod:`~binsim.report.gain_table` - the headline and gain tables (per point: AR per method, instances, visibility, gain)
- :mod:`~binsim.report.figures` - headless pyplot, ``save_figure``, ``write_png``
- :mod:`~binsim.report.plots` - a study's plots
- :mod:`~binsim.report.qualitative` - pose contours and triplet correspondences
- :mod:`~binsim.report.html` - self-contained HTML pieces: embedded figures, rows, folded blocks, the page
- :mod:`~binsim.report.study_report` - the stress report's layout: the answer first, the details folded
"""
