"""Whether the thesis protocol reproduces the thesis, seed by seed: the rule fixed before its runs.

The thesis's own seeds (the last 200 macro-episodes of each of its 10 training logs per agent,
and its 10 evaluation logs per agent on FloorPlan13–15) are :data:`THESIS_SEEDS`. The rule:

* **A2C agents** (deterministic-looking across seeds): a split is reproduced when the mean Node
  Recall over our seeds is within :data:`A2C_RECALL` of the thesis's mean (train ±0.02, test
  ±0.03), the mean steps within ±2 of the thesis's, and *every* seed's recall inside the
  thesis's per-seed range widened by :data:`RANGE_MARGIN` (0.03) on both sides.
* **REINFORCE agents** (two modes: seeds that run to the cap, seeds that collapse): compared as
  distributions. A seed *runs to the cap* with mean steps ≥ :data:`CAP_STEPS` (35) and
  *collapses* with ≤ :data:`COLLAPSE_STEPS` (16). The shares of the two modes are compared with
  the thesis's by Fisher's exact test (reproduced while p ≥ 0.05), and each mode that both have
  must have a mean recall within ±0.03 of the thesis's in that mode.

The thesis's logs give each agent's per-seed recalls and steps as two lists; the recall of each
thesis seed in a mode is taken by rank (the k-th shortest seed is paired with the k-th lowest
recall: longer episodes see more), which is an assumption where the logs are not paired.
"""

from __future__ import annotations

import numpy as np
from scipy.stats import fisher_exact

#: Agent → split → (per-seed Node Recall, per-seed mean steps), from the thesis's logs.
THESIS_SEEDS: dict[str, dict[str, tuple[tuple[float, ...], tuple[float, ...]]]] = {
    "a2c_lstm": {
        "train": ((0.808, 0.820, 0.821, 0.823, 0.824, 0.825, 0.840, 0.842, 0.842, 0.856),
                  (26.6,)),  # steps 24.2–29.9 per seed, 26.6 ± 1.9: only the mean is used
        "test": ((0.818, 0.844, 0.849, 0.849, 0.861, 0.876, 0.897, 0.899, 0.901, 0.915),
                 (22.7, 23.0, 24.3, 24.9, 26.8, 28.1, 29.4, 29.4, 32.4, 35.2))},
    "a2c_transformer": {
        "train": ((0.803, 0.810, 0.811, 0.817, 0.818, 0.822, 0.823, 0.824, 0.825, 0.828),
                  (26.1,)),  # 25.0–26.6 per seed
        "test": ((0.797, 0.813, 0.820, 0.826, 0.850, 0.853, 0.873, 0.876, 0.909, 0.919),
                 (20.1, 20.8, 23.1, 24.7, 26.5, 28.6, 29.7, 32.3, 32.6, 35.8))},
    "reinforce_lstm": {
        "train": ((0.448, 0.499, 0.540, 0.603, 0.688, 0.689, 0.819, 0.834, 0.837, 0.837),
                  (38.1, 4.8, 39.9, 36.0, 23.1, 7.0, 15.8, 40.0, 10.3, 40.0)),
        "test": ((0.424, 0.528, 0.545, 0.564, 0.673, 0.698, 0.861, 0.875, 0.881, 0.886),
                 (4.7, 6.0, 6.1, 6.9, 11.3, 18.3, 40.0, 40.0, 40.0, 40.0))},
    "reinforce_transformer": {
        "train": ((0.612, 0.626, 0.627, 0.628, 0.643, 0.684, 0.849, 0.852, 0.852, 0.862),
                  (40.0, 27.5, 39.9, 14.9, 13.2, 15.8, 40.0, 14.5, 40.0, 14.9)),
        "test": ((0.585, 0.603, 0.629, 0.647, 0.765, 0.872, 0.880, 0.886, 0.892, 0.932),
                 (7.4, 11.4, 12.9, 14.8, 23.0, 39.8, 39.9, 40.0, 40.0, 40.0))},
}
A2C_RECALL = {"train": 0.02, "test": 0.03}
A2C_STEPS = 2.0
RANGE_MARGIN = 0.03
CAP_STEPS, COLLAPSE_STEPS = 35.0, 16.0
MODE_RECALL = 0.03
ALPHA = 0.05
EPS = 1e-9  # a difference of exactly the tolerance, up to float rounding, is within it


def modes(steps: np.ndarray) -> np.ndarray:
    """Each seed's mode by its mean steps: ``"cap"``, ``"collapse"`` or ``"between"``."""
    steps = np.asarray(steps, dtype=float)
    return np.where(steps >= CAP_STEPS, "cap",
                    np.where(steps <= COLLAPSE_STEPS, "collapse", "between"))


def _thesis_by_mode(agent: str, split: str) -> dict[str, float]:
    """The thesis's mean recall in each mode, its seeds paired by rank (module docstring)."""
    recall, steps = (np.sort(np.asarray(x, dtype=float)) for x in THESIS_SEEDS[agent][split])
    kinds = modes(steps)
    return {m: float(recall[kinds == m].mean()) for m in ("cap", "collapse")
            if (kinds == m).any()}


def _verdict(checks: dict[str, bool], detail: str) -> dict:
    return {"reproduced": all(checks.values()), "detail": detail,
            "failed": [k for k, ok in checks.items() if not ok]}


def a2c_verdict(agent: str, split: str, recall: np.ndarray, steps: np.ndarray) -> dict:
    """The A2C rule on our per-seed means ``recall`` / ``steps`` (one value per seed)."""
    t_recall, t_steps = (np.asarray(x, dtype=float) for x in THESIS_SEEDS[agent][split])
    low, high = t_recall.min() - RANGE_MARGIN, t_recall.max() + RANGE_MARGIN
    d_recall, d_steps = recall.mean() - t_recall.mean(), steps.mean() - t_steps.mean()
    outside = int(((recall < low - EPS) | (recall > high + EPS)).sum())
    checks = {"mean recall": abs(d_recall) <= A2C_RECALL[split] + EPS,
              "mean steps": abs(d_steps) <= A2C_STEPS + EPS, "every seed in range": outside == 0}
    return _verdict(checks, f"recall {d_recall:+.4f} (±{A2C_RECALL[split]}), steps "
                            f"{d_steps:+.1f} (±{A2C_STEPS:g}), {outside} of {len(recall)} seeds "
                            f"outside [{low:.3f}, {high:.3f}]")


def reinforce_verdict(agent: str, split: str, recall: np.ndarray, steps: np.ndarray) -> dict:
    """The REINFORCE rule: mode shares by Fisher's exact test, each shared mode's recall."""
    ours, theirs = modes(steps), modes(THESIS_SEEDS[agent][split][1])
    table = [[int((ours == "cap").sum()), int((ours == "collapse").sum())],
             [int((theirs == "cap").sum()), int((theirs == "collapse").sum())]]
    p = float(fisher_exact(table)[1]) if sum(table[0]) else float("nan")
    thesis_modes = _thesis_by_mode(agent, split)
    recall_diffs = {m: float(recall[ours == m].mean()) - r for m, r in thesis_modes.items()
                    if (ours == m).any()}
    checks = {"mode shares": bool(p >= ALPHA),
              "mode recall": all(abs(d) <= MODE_RECALL + EPS for d in recall_diffs.values())}
    diffs = ", ".join(f"{m} {d:+.4f}" for m, d in recall_diffs.items()) or "no mode in common"
    return _verdict(checks, f"cap / collapse seeds {table[0][0]} / {table[0][1]} of "
                            f"{len(steps)} vs the thesis's {table[1][0]} / {table[1][1]} of 10 "
                            f"(Fisher p {p:.2f}); recall by mode {diffs} (±{MODE_RECALL})")


def seed_verdict(agent: str, split: str, recall: np.ndarray, steps: np.ndarray) -> dict:
    """The rule for ``agent`` (a key of :data:`THESIS_SEEDS`) on ``split`` (``"train"`` /
    ``"test"``) over our per-seed means: ``{"reproduced": bool, "detail": str, "failed":
    [checks]}``."""
    rule = a2c_verdict if agent.startswith("a2c") else reinforce_verdict
    return rule(agent, split, np.asarray(recall, dtype=float), np.asarray(steps, dtype=float))


#: What the report says the rule is.
RULE_TEXT = ("A2C: mean recall within ±0.02 (train) / ±0.03 (test) and mean steps within ±2 of "
             "the thesis's, every seed inside its per-seed range widened by 0.03. REINFORCE: the "
             "shares of seeds that run to the cap (≥ 35 steps) and collapse (≤ 16) against the "
             "thesis's (Fisher's exact test, p ≥ 0.05), each mode's recall within ±0.03.")
