"""What a bop_toolkit AR of the results CSVs of ``binsim eval`` means, beside binsim's pair AR.

Two numbers with two definitions, shown side by side in ``summary.md``:

- pair AR (binsim's table, the paper's): one target per anchor -> instance pair; the estimate
  of instance j is the relative pose composed with the anchor's GT pose, scored against j's GT
  pose (its own identity, no matching);
- BOP AR of the CSV (what bop_toolkit's ``eval_bop19_pose.py`` and ``binsim score`` report):
  the CSV's rows are unlabelled estimates, matched greedily to the GT instances of their
  object in ``test_targets_bop19.json`` (visib_fract >= 0.1), pooled over every such instance.
  The anchors have no row (their pose is the input, not an estimate), so they count as
  misses: an exact method gets about pairs / targets, not 1; and an estimate may be matched
  to another instance than the one it was made for.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from binsim.bop.reader import BopFormatError
from binsim.bop.results_csv import bop_results_filename
from binsim.report.summary_table import ar_or_without_vsd
from binsim.report.table import Column, Table, to_markdown

BOP_AR_DEFINITIONS = (
    "pair AR = binsim's AR over anchor -> instance pairs (the paper's; the table above). "
    "BOP AR = bop_toolkit's eval_bop19_pose.py AR of the CSV (= `binsim score`): rows matched to the GT "
    "instances of test_targets_bop19.json (visib_fract >= 0.1) without instance identity; the anchors have "
    "no row and count as misses, so an exact method scores about pairs / targets."
)


def bop_files_table(summaries: Mapping[str, Mapping[str, Any]], files: Mapping[str, str],
                    scores: Mapping[str, Mapping[str, Any]]) -> Table:
    """One row per method: its CSV, pairs and pair AR, BOP targets and BOP AR of the CSV."""
    columns = [Column("method", "method"), Column("file", "results CSV"), Column("pairs", "pairs"),
               Column("pair_ar", "pair AR", "pct"), Column("targets", "BOP targets"),
               Column("bop_ar", "BOP AR of the CSV", "pct")]
    rows = [[method, files[method], summaries[method]["overall"]["n_targets"],
             ar_or_without_vsd(summaries[method]["overall"]), scores[method]["n_targets"], scores[method]["AR"]]
            for method in files]
    return Table.build(columns, rows)


def bop_files_markdown(summaries: Mapping[str, Mapping[str, Any]], files: Mapping[str, str],
                       scores: Mapping[str, Mapping[str, Any]]) -> str:
    """The ``summary.md`` section on the results CSVs, with both definitions."""
    return "\n".join(["BOP results files:", "", to_markdown(bop_files_table(summaries, files, scores)), "",
                      BOP_AR_DEFINITIONS, ""])


def method_files(methods: Sequence[str], dataset: str, split: str) -> dict[str, str]:
    """method -> BOP results file name; refuses two methods that would share a file."""
    files = {m: bop_results_filename(m, dataset, split) for m in methods}
    names = list(files.values())
    clash = sorted({m for m in methods if names.count(files[m]) > 1})
    if clash:
        raise BopFormatError(f"methods {clash} share the BOP results file name {files[clash[0]]!r}; rename one")
    return files
