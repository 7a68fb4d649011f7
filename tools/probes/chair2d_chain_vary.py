"""The 2D chair chain over the 30 drawn bodies of ``scenario_outcomes.py --vary`` seeds 0-29 (issue 14 probe).

usage: python tools/probes/chair2d_chain_vary.py   (from the repository root)
Runs ``terminator`` up to 10.9 s on each seed's drawn body and floor and counts the seeds whose sequence is
exactly balance > sit > lean-forward > rise > balance; prints the others with their bodies.
"""

from __future__ import annotations

import sys
sys.path.insert(0, "benchmarks")
from concurrent.futures import ProcessPoolExecutor
import scenario_outcomes as so
from stuntman.learn.variation import BodyFloorDistribution
PREFIX = ["balance", "sit", "lean-forward", "rise", "balance"]
def one(seed):
    import stuntman
    b = so.drawn_body(seed, BodyFloorDistribution().validate())
    r = stuntman.run("terminator", seed=seed, write=False, params=b, duration=10.9)
    seq = r.summary["characters"]["c0"]["sequence"]
    return seed, seq[:5] == PREFIX and len(seq) == 5, seq, b
with ProcessPoolExecutor(2) as ex:
    res = list(ex.map(one, range(30)))
print(sum(ok for _, ok, _, _ in res), "/30 reach balance after sit > lean-forward > rise")
for s, ok, seq, b in res:
    if not ok:
        print(" ", s, seq, b)
