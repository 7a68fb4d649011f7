"""Arbitration by predicted success: how often the chosen controller succeeds, hand-written vs learned vs both.

    python benchmarks/policy_arbitration.py --learned MODELS_DIR --n 200 --seed 1000 [--out results.json]

``MODELS_DIR`` holds ``balance-terminator2d.skops`` and ``policy-balance-terminator2d.skops`` (``stuntman learn
sample`` + ``stuntman learn train``, on starts other than these: a different seed). For each of ``n`` starts
(the paper's perturbation process with the sampling bounds: balance's nominal start, a pelvis push of
U[0, ``--force-max``] N for 0.3 s, target offsets up to 0.08 rad) both controllers are run from the identical
state (the same random stream; the features are checked equal) and labelled by their post-conditions
(``learn.episode``). Then, at the hand-over state, with the learned pre-conditions attached as in
``stuntman run --learned``:

* ``balance alone``: the pool has only ``balance``; it is chosen when it scores above 0;
* ``policy alone``: only ``policy-balance``;
* ``both, integer scores``: the paper's rule (highest score, ties by pool order: ``balance`` first);
* ``both, predicted success``: ``--arbitration success`` (``control.supervisor.rank_by_success``);
* ``oracle``: a chosen-able controller that succeeded exists (an upper bound for any rule).

And "ungated" (pre-conditions ignored, a controller always runs): ``balance``, ``policy-balance``, the
higher calibrated probability (``predicted success``), and the oracle (either succeeded).

A start counts as a success for a rule when the rule chose a controller and that controller succeeded
(choosing none means the fallback takes over, which does not balance). Also printed: each controller's
success rate when run unconditionally. Not collected by pytest; minutes of CPU.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from stuntman.control.supervisor import pick, rank_by_success, score_pool  # noqa: E402
from stuntman.controllers import registry as creg  # noqa: E402
from stuntman.learn.episode import PerturbationBounds, PerturbedStart  # noqa: E402
from stuntman.learn.online import attach_learned  # noqa: E402
from stuntman.learn.sampling import DEFAULT_SAMPLING_BOUNDS  # noqa: E402
from stuntman.learn.success import attach_success  # noqa: E402

KIND = "terminator2d"
POOL = ("balance", "policy-balance")


def run(learned: Path, n: int, seed: int, bounds: PerturbationBounds) -> dict:
    streams = np.random.SeedSequence(seed).spawn(n)
    rows = []
    pool = None
    t0 = time.perf_counter()
    for i, ss in enumerate(streams):
        starts = [PerturbedStart(name, KIND, np.random.default_rng(ss), bounds) for name in POOL]
        if not np.array_equal(starts[0].features, starts[1].features):
            raise RuntimeError(f"start {i}: the two controllers' starts differ")
        if pool is None:  # controllers only read the sensors they are given: one pool serves every start
            ch = starts[0].ch
            pool = {POOL: [creg.make(name, ch.info) for name in POOL]}
            attach_learned([ch], {ch.name: pool[POOL]}, learned)
            attach_success([ch], {ch.name: pool[POOL]}, learned)
        s = starts[0].s
        both = pool[POOL]
        scores = score_pool(both, s, None)
        integer = pick(both, scores)
        ranked, probs = rank_by_success(both, scores, integer, s)
        probs = {c.name: (f(s) if (f := getattr(c, "success_probability", None)) else None) for c in both}
        labels = {name: st.finish().label > 0 for name, st in zip(POOL, starts)}
        rows.append({"i": i, "push_n": starts[0].magnitude, "push_dir_deg": starts[0].direction,
                     "scores": scores, "p": probs, "label": labels,
                     "integer": integer.name if integer else None, "success_rule": ranked.name if ranked else None})
    wall = time.perf_counter() - t0

    def rate(pred) -> float:
        return sum(bool(pred(r)) for r in rows) / len(rows)

    table = {
        "balance alone": rate(lambda r: r["scores"]["balance"] > 0 and r["label"]["balance"]),
        "policy alone": rate(lambda r: r["scores"]["policy-balance"] > 0 and r["label"]["policy-balance"]),
        "both, integer scores": rate(lambda r: r["integer"] and r["label"][r["integer"]]),
        "both, predicted success": rate(lambda r: r["success_rule"] and r["label"][r["success_rule"]]),
        "oracle": rate(lambda r: any(r["scores"][k] > 0 and r["label"][k] for k in POOL)),
    }
    unconditional = {k: rate(lambda r, k=k: r["label"][k]) for k in POOL}

    def by_p(r) -> str:  # ungated: the higher calibrated probability (unknown counts as 0; ties: pool order)
        return max(POOL, key=lambda k: -1.0 if r["p"][k] is None else r["p"][k])

    ungated = {"balance": unconditional["balance"], "policy-balance": unconditional["policy-balance"],
               "predicted success": rate(lambda r: r["label"][by_p(r)]),
               "oracle": rate(lambda r: any(r["label"].values()))}
    chosen = {
        "balance alone": rate(lambda r: r["scores"]["balance"] > 0),
        "policy alone": rate(lambda r: r["scores"]["policy-balance"] > 0),
        "both, integer scores": rate(lambda r: r["integer"]),
        "both, predicted success": rate(lambda r: r["success_rule"]),
    }
    switched = sum(r["integer"] != r["success_rule"] for r in rows)
    # calibration check: mean predicted probability vs observed success, per controller, where known
    calib = {}
    for k in POOL:
        known = [r for r in rows if r["p"][k] is not None]
        if known:
            calib[k] = {"n": len(known), "mean_p": float(np.mean([r["p"][k] for r in known])),
                        "observed": float(np.mean([r["label"][k] for r in known])),
                        "brier": float(np.mean([(r["p"][k] - r["label"][k]) ** 2 for r in known]))}
    return {"n": n, "seed": seed, "bounds": bounds.__dict__, "success_rate": table, "chosen_rate": chosen,
            "unconditional_success_rate": unconditional, "ungated_success_rate": ungated, "rule_changed_choice": switched, "calibration": calib,
            "wall_s": round(wall, 1), "rows": rows}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--learned", type=Path, required=True, help="directory of <controller>-terminator2d.skops")
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--force-max", type=float, default=DEFAULT_SAMPLING_BOUNDS.force_max_n)
    ap.add_argument("--out", type=Path, default=None, help="write the full results (JSON)")
    args = ap.parse_args()
    b = DEFAULT_SAMPLING_BOUNDS
    res = run(args.learned, args.n, args.seed, PerturbationBounds(args.force_max, b.duration_s, b.target_offset_rad))
    print(f"{args.n} perturbed starts (push U[0, {args.force_max:g}] N, 0.3 s; seed {args.seed}), {res['wall_s']} s")
    print(f"{'rule':<26} {'chose a controller':>18} {'chosen succeeded':>17}")
    for k, v in res["success_rate"].items():
        c = res["chosen_rate"].get(k)
        print(f"{k:<26} {'' if c is None else f'{100 * c:.0f}%':>18} {100 * v:>16.0f}%")
    print("ungated (always run; pre-conditions ignored): "
          + ", ".join(f"{k} {100 * v:.0f}%" for k, v in res["ungated_success_rate"].items()))
    print(f"predicted success changed the integer rule's choice at {res['rule_changed_choice']} starts")
    for k, c in res["calibration"].items():
        print(f"calibration {k}: n={c['n']} mean P {c['mean_p']:.2f} vs observed {c['observed']:.2f}, "
              f"Brier {c['brier']:.3f}")
    if args.out is not None:
        args.out.write_text(json.dumps(res, indent=1, default=float) + "\n")


if __name__ == "__main__":
    main()
