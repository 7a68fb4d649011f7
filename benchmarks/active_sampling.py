"""Uniform (paper) vs active sampling: test accuracy against the number of labelled episodes.

Writes active_sampling.png (one panel per controller), active_sampling.csv and .md into --out.
Usage: python benchmarks/active_sampling.py [--out runs/active] [--budgets 40 80 160 320] [--test 300]
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from stuntman.learn.active import learning_curves  # noqa: E402

CONTROLLERS = [("balance", "terminator2d"), ("step-to-stand", "terminator2d"), ("sit", "terminator2d"),
               ("balance", "skeleton3d")]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="runs/active")
    ap.add_argument("--budgets", type=int, nargs="+", default=[40, 80, 160, 320])
    ap.add_argument("--test", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    curves = []
    for ctrl, kind in CONTROLLERS:
        c = learning_curves(ctrl, kind, a.budgets, a.test, seed=a.seed)
        curves.append((kind, c))
        print(f"{ctrl} ({kind}): test success fraction {c.test_success_fraction:.2f}; uniform "
              f"{[round(x, 3) for x in c.uniform]}, active {[round(x, 3) for x in c.active]} "
              f"({c.screened} candidates screened; {c.seconds_uniform:.0f} s / {c.seconds_active:.0f} s)")
    fig, axes = plt.subplots(1, len(curves), figsize=(4 * len(curves), 3.2), squeeze=False)
    for ax, (kind, c) in zip(axes[0], curves):
        ax.plot(c.budgets, c.uniform, "o-", label="uniform (paper)")
        ax.plot(c.budgets, c.active, "s-", label="active")
        ax.set_title(f"{c.controller} ({kind})")
        ax.set_xlabel("labelled episodes")
        ax.set_ylabel("test accuracy")
        ax.set_xscale("log", base=2)
        ax.grid(alpha=0.3)
    axes[0][0].legend()
    fig.tight_layout()
    fig.savefig(out / "active_sampling.png", dpi=110)
    plt.close(fig)
    with open(out / "active_sampling.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["controller", "character", "budget", "uniform", "active", "test_size", "test_success_fraction"])
        for kind, c in curves:
            for b, u, v in zip(c.budgets, c.uniform, c.active):
                w.writerow([c.controller, kind, b, u, v, c.test_size, c.test_success_fraction])
    lines = ["| controller | character | " + " | ".join(f"n={b}" for b in a.budgets) + " |",
             "|---|---|" + "---|" * len(a.budgets)]
    for kind, c in curves:
        cells = [f"{100 * u:.1f} / {100 * v:.1f}" for u, v in zip(c.uniform, c.active)]
        lines.append(f"| {c.controller} | {kind} | " + " | ".join(cells) + " |")
    lines.append("\nCells: test accuracy % with uniform (paper) / active sampling at equal labelled-episode budgets.")
    (out / "active_sampling.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
