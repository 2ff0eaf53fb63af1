"""The report's layout-symmetry table: symmetric split minus its base split, per agent."""

from __future__ import annotations

import numpy as np
import pandas as pd

from sb3_essgg.experiments.symmetry import symmetry_lines, symmetry_table


def _per_seed(rows):
    return pd.DataFrame([{"who": w, "kind": "agent" if "@" not in w else "random_eq",
                          "split": s, "visibility_update": "every_step", "seed": seed,
                          "node_recall": nr, "steps": st} for w, s, seed, nr, st in rows])


def test_symmetry_table_pairs_each_symmetric_split_with_its_base():
    rng = np.random.default_rng(0)
    same = [rng.uniform(0.95, 1.0, 100) for _ in range(2)]
    worse = [x - 0.1 for x in same]
    better = [x + 0.05 for x in same]
    recalls = {("a", "test", "every_step", "a"): same,
               ("a", "test-d4", "every_step", "a"): [x.copy() for x in same],
               ("b", "test", "every_step", "b"): same,
               ("b", "test-d4", "every_step", "b"): worse,
               ("d", "test", "every_step", "d"): same,
               ("d", "test-d4", "every_step", "d"): better,  # a gain is no failure
               ("c", "test-d4", "every_step", "c"): same,  # no base split: no row
               ("random_eq@a", "test-d4", "every_step", "a"): worse}  # not an agent: no row
    per_seed = _per_seed([(w, s, k, float(np.mean(r[k])), 20.0 + k)
                          for (w, s, _, _), r in recalls.items() for k in range(2)])
    tab = symmetry_table(per_seed, recalls).set_index("agent")
    assert list(tab.index) == ["a", "b", "d"]
    assert bool(tab.loc["d", "holds"]) and tab.loc["d", "ci_low"] > 0.03
    assert tab.loc["a", "diff"] == 0.0 and bool(tab.loc["a", "holds"])
    assert abs(tab.loc["b", "diff"] + 0.1) < 1e-9 and not bool(tab.loc["b", "holds"])
    assert tab.loc["b", "ci_high"] < -0.05 and tab.loc["b", "steps"] == 20.5
    assert tab.loc["b", "base"] == "test" and tab.loc["b", "symmetric"] == "test-d4"
    lines = symmetry_lines(tab.reset_index())
    assert lines[0].startswith("## Layout symmetry") and lines[-3].endswith("| no |")
    assert symmetry_lines(symmetry_table(per_seed.iloc[:0], {})) == []
