"""PROSE on the PRENCH twins beside the paper's real-data AR: the sim-to-real table.

    .venv/bin/python benchmarks/sim_to_real.py IC-BIN=DATA/icbin_like IC-MI=DATA/icmi_like \\
        XYZ-IBD=DATA/xyzibd_like --out OUT [--variant defaults defaults-no-sync paper] [--scenes 0 1 2] \\
        [--workers 1] [--force]

Each argument pairs a paper dataset (``binsim.eval.prench_paper.PAPER_ROWS``) with a binsim
twin generated for it (``binsim generate scenarios/icbin_like.yaml ...``). Every variant of
``study_prose_accuracy.VARIANTS`` is evaluated (or resumed) on every twin with VSD, into
``OUT/<dataset folder>/<variant>/``, exactly as that study does (prose and prose-coarse share
an image's features). The table gives, per twin and
variant:

- ``BOP AR`` = mean(AR_VSD, AR_MSSD, AR_MSPD), the paper's AR (BOP19), and ``AR (MSSD+MSPD)/2``
  under its own name (the names of docs/prose_accuracy.md), each with a 95 % bootstrap interval that resamples whole images (the
  pairs of an image share its anchor);
- ``BOP AR`` per PRENCH difficulty, with its interval and pair count;
- the paper's real-data AR of its PROSE with synchronisation beside the variants that
  synchronise, and without (its "before") beside the ``-coarse`` ones
  (``binsim.eval.prench_paper.PAPER_AR``), and per difficulty where the paper's text gives one.
  ``prose-paper`` is binsim's implementation of the paper's configuration; ``prose`` departs
  from it where that was measured to help.

The paper evaluates on the real datasets, binsim on synthetic twins whose PRENCH statistics are
calibrated to the paper's table (docs/prench.md): a gap between the columns is the sim-to-real
gap plus whatever of the real data the twin does not model; it is not an error of either.
Prints the table in Markdown and writes ``OUT/sim_to_real.md``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from binsim.eval.params import PRENCH_DIFFICULTIES
from binsim.eval.prench_paper import AR_CITATION, PAPER_AR, PAPER_AR_BY_DIFFICULTY, PAPER_ROWS
from binsim.runner.records import PairRecord
from binsim.study.stats import Interval, bootstrap_mean, image_of, pair_scores
from study_prose_accuracy import VARIANTS, add_run_arguments, evaluate_all, seconds_per_image

#: Bootstrap resamples and the stream they are drawn from (fixed: the same records give the same table).
BOOTSTRAP_SAMPLES = 2000
BOOTSTRAP_SEED = 0


def pair_ar(records: Sequence[PairRecord]) -> tuple[np.ndarray, np.ndarray]:
    """Each pair's share of the two ARs: (BOP AR score, (MSSD+MSPD)/2 score), each (n,) in [0, 1]."""
    targets = [r.target() for r in records]
    return pair_scores(targets), pair_scores(targets, vsd=False)


def interval(scores: np.ndarray, records: Sequence[PairRecord]) -> Interval:
    """Mean of ``scores`` (n,) with its image-clustered bootstrap interval (95 %)."""
    return bootstrap_mean(scores, groups=[image_of(r.key) for r in records], samples=BOOTSTRAP_SAMPLES,
                          rng=BOOTSTRAP_SEED)


def cell(value: Interval) -> str:
    """``38.2 [31.0, 45.1]`` in %; ``-`` for an empty sample."""
    if value.n == 0:
        return "-"
    return f"{100 * value.value:.1f} [{100 * value.low:.1f}, {100 * value.high:.1f}]"


def paper_cell(table: Mapping[str, Mapping[str, float]], dataset: str, key: str) -> str:
    """A paper figure as text; ``-`` where the paper gives none."""
    value = table.get(dataset, {}).get(key)
    return "-" if value is None else f"{value:.1f}"


def row(dataset: str, twin: str, variant: str, records: Sequence[PairRecord]) -> str:
    """One table row: pairs, images, both ARs, AR per difficulty, s / image, the paper's AR."""
    method = VARIANTS[variant][0]
    bop, without_vsd = pair_ar(records)
    difficulty = np.array([r.difficulty for r in records])
    per_difficulty = []
    for name in PRENCH_DIFFICULTIES:
        chosen = [r for r, d in zip(records, difficulty) if d == name]
        per_difficulty.append(f"{cell(interval(bop[difficulty == name], chosen))} ({len(chosen)})")
    images = len({image_of(r.key) for r in records})
    seconds = seconds_per_image(records)
    synchronised = not method.endswith("-coarse")
    paper_by_difficulty = " / ".join(paper_cell(PAPER_AR_BY_DIFFICULTY, dataset, d) for d in PRENCH_DIFFICULTIES)
    cells = [dataset, twin, variant, method, str(len(records)), str(images), cell(interval(bop, records)),
             cell(interval(without_vsd, records)), *per_difficulty, "-" if seconds is None else f"{seconds:.1f}",
             paper_cell(PAPER_AR, dataset, "with sync" if synchronised else "without sync"),
             paper_by_difficulty if synchronised else "-"]
    return "| " + " | ".join(cells) + " |"


def table(results: Mapping[tuple[str, str, str], Sequence[PairRecord]]) -> str:
    """The Markdown table of every (paper dataset, twin folder, variant)'s records."""
    head = ["paper dataset", "twin", "variant", "method", "pairs", "images", "BOP AR [95 %]", "AR (MSSD+MSPD)/2 [95 %]",
            *(f"BOP AR {d} [95 %] (pairs)" for d in PRENCH_DIFFICULTIES), "s / image", "paper PROSE AR (real)",
            "paper PROSE AR easy / medium / hard"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += [row(*key, records) for key, records in results.items()]
    return ("In %: BOP AR = mean(AR_VSD, AR_MSSD, AR_MSPD), the paper's AR (BOP19); intervals resample whole "
            f"images ({BOOTSTRAP_SAMPLES} resamples). Paper: {AR_CITATION}.\n\n" + "\n".join(lines) + "\n")


def twin_argument(text: str) -> tuple[str, Path]:
    """``IC-BIN=path`` as (paper dataset, path); argparse's error for anything else."""
    name, sep, path = text.partition("=")
    if not sep or name not in PAPER_ROWS or not path:
        raise argparse.ArgumentTypeError(f"expected PAPER_DATASET=FOLDER with PAPER_DATASET one of {list(PAPER_ROWS)}; "
                                         f"got {text!r}")
    return name, Path(path)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("twins", nargs="+", type=twin_argument, help="PAPER_DATASET=FOLDER, e.g. IC-BIN=data/icbin")
    add_run_arguments(parser, ["defaults", "defaults-no-sync", "paper"])
    args = parser.parse_args(argv)
    evaluated = evaluate_all([folder for _, folder in args.twins], args, vsd=True, prog="sim_to_real")
    if evaluated is None:
        return 2
    results = {(dataset, folder.name, variant): records for dataset, folder in args.twins
               for variant, records in evaluated[folder].items()}
    text = table(results)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "sim_to_real.md").write_text(text)
    print(text)
    return 0

if __name__ == "__main__":
    sys.exit(main())
