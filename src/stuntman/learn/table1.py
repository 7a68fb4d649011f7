"""The paper's Table 1: learned SVM and NN pre-conditions for nine 2D controllers.

For each row: sample a training set and an independent test set (different seeds) with the paper's sizes
(times ``scale``), train the polynomial SVM (cross-validated on the training set only) and the
nearest-neighbour baseline, and report test accuracies beside the paper's, with training times.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from pathlib import Path

from stuntman.learn.classify import train_nn, train_svm
from stuntman.learn.sampling import DatasetError, load, sample

# paper name: (our controller, start variant or None, train size, test size, paper NN %, paper SVM %)
PAPER_TABLE1 = {
    "StepToStand": ("step-to-stand", None, 8999, 9110, 80.97, 87.29),
    "LyingOnBellyToKneel": ("kneel", None, 4200, 4223, 93.27, 94.46),  # kneel's nominal start is prone
    "LyingOnBackToKneel": ("kneel-from-back", None, 2234, 1879, 100.0, 100.0),
    "BendToStand": ("rise", None, 6926, 14272, 98.05, 99.77),
    "StandInPlace": ("balance", None, 17317, 20393, 83.63, 87.67),
    "Walk": ("walk", None, 11020, 8658, 92.78, 97.73),
    "StandToSit": ("sit", None, 1100, 1286, 64.15, 69.60),
    "StandToStep": ("stand-to-step", None, 16999, 17870, 72.12, 79.18),
    "KneelToStand": ("kneel-to-stand", None, 6000, 11998, 79.45, 85.06),
}
PAPER_POLY_TRAIN_S = 8676.0  # the paper: 11,020 samples, polynomial kernel, 733 MHz PIII
TRAIN_SEED, TEST_SEED = 1, 2
KIND = "terminator2d"


@dataclasses.dataclass
class Row:
    paper_name: str
    controller: str
    n_train: int
    n_test: int
    success_fraction: float
    nn: float
    svm: float
    svm_train_s: float
    paper_nn: float
    paper_svm: float
    note: str = ""


def run_table1(out: str | Path, scale: float = 1.0, workers: int | None = None, progress: bool = False,
               rows: list[str] | None = None) -> list[Row]:
    from stuntman.controllers import registry as creg

    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise DatasetError(f"cannot create {out}: {e.strerror or e}") from None
    reg = creg.registry()
    results = []
    for paper_name, (ctrl, variant, n_tr, n_te, p_nn, p_svm) in PAPER_TABLE1.items():
        if rows and paper_name not in rows:
            continue
        n_tr_s, n_te_s = max(20, int(round(n_tr * scale))), max(20, int(round(n_te * scale)))
        if ctrl not in reg or not any(KIND in c.characters for c, _ in reg[ctrl]):
            results.append(Row(paper_name, ctrl, n_tr_s, n_te_s, math.nan, math.nan, math.nan, math.nan, p_nn, p_svm,
                               f"controller {ctrl!r} not available"))
            continue
        tag = ctrl + (f"-{variant}" if variant else "")
        try:
            sample(ctrl, KIND, n_tr_s, out / f"{tag}-train", seed=TRAIN_SEED, workers=workers, progress=progress,
                   variant=variant)
            sample(ctrl, KIND, n_te_s, out / f"{tag}-test", seed=TEST_SEED, workers=workers, progress=progress,
                   variant=variant)
        except KeyError as e:  # e.g. a start variant the controller does not offer yet
            results.append(Row(paper_name, ctrl, n_tr_s, n_te_s, math.nan, math.nan, math.nan, math.nan, p_nn, p_svm,
                               str(e.args[0] if e.args else e)))
            continue
        tr, te = load(out / f"{tag}-train"), load(out / f"{tag}-test")
        frac = float((tr.y > 0).mean())
        try:
            svm = train_svm(tr.X, tr.y, "poly", calibrate=False)
            nn = train_nn(tr.X, tr.y)
            results.append(Row(paper_name, ctrl, tr.n, te.n, frac, 100 * nn.accuracy(te.X, te.y),
                               100 * svm.accuracy(te.X, te.y), svm.train_seconds, p_nn, p_svm))
        except ValueError as e:
            results.append(Row(paper_name, ctrl, tr.n, te.n, frac, math.nan, math.nan, math.nan, p_nn, p_svm, str(e)))
    write_table(results, out)
    return results


def write_table(rows: list[Row], out: Path) -> None:
    fields = [f.name for f in dataclasses.fields(Row)]
    with open(out / "table1.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(fields)
        for r in rows:
            w.writerow([getattr(r, f) for f in fields])
    (out / "table1.md").write_text(markdown(rows))


def _pct(v: float) -> str:
    return "n/a" if math.isnan(v) else f"{v:.2f}%"


def markdown(rows: list[Row]) -> str:
    lines = ["| Controller | ours | train | test | successes | NN | SVM (poly) | SVM train s | paper NN | paper SVM | note |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        frac = "n/a" if math.isnan(r.success_fraction) else f"{100 * r.success_fraction:.0f}%"
        ts = "n/a" if math.isnan(r.svm_train_s) else f"{r.svm_train_s:.1f}"
        lines.append(f"| {r.paper_name} | {r.controller} | {r.n_train} | {r.n_test} | {frac} | {_pct(r.nn)} | "
                     f"{_pct(r.svm)} | {ts} | {r.paper_nn:.2f}% | {r.paper_svm:.2f}% | {r.note} |")
    lines.append("")
    lines.append(f"Paper: SVM training took {PAPER_POLY_TRAIN_S:,.0f} s for 11,020 samples (polynomial kernel, "
                 "733 MHz Pentium III).")
    return "\n".join(lines) + "\n"
