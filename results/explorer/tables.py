"""Print the markdown tables of results/explorer/README.md from the benchmark JSON files.

``python results/explorer/tables.py`` (run from the repository root).
"""

from __future__ import annotations

import json
from pathlib import Path

HERE = Path(__file__).parent


def cell(entry: dict) -> str:
    p = entry["pooled"]
    return f"{p['node_recall']:.3f} ± {p['ci95']:.3f} | {p['mean_steps']:.2f}"


def main() -> None:
    oracle = json.loads((HERE / "baselines" / "oracle.json").read_text())
    print("| run | policy | split | agent NR ± CI95 | steps | random (equal length) NR ± CI95 "
          "| steps | frontier (budget) NR ± CI95 | steps | oracle NR ± CI95 | steps |")
    print("|---" * 11 + "|")
    for run in sorted(p for p in HERE.iterdir() if (p / "benchmark.json").is_file()):
        bench = json.loads((run / "benchmark.json").read_text())
        front = (json.loads((run / "frontier.json").read_text())
                 if (run / "frontier.json").is_file() else None)
        for split in ("train", "test"):
            for policy in ("stochastic", "deterministic"):
                f = (f"{cell(front[split]['frontier'])} (B={front[split]['frontier']['budget']})"
                     if front and policy == "deterministic" else "— | —")
                print(f"| {run.name} | {policy} | {split} | {cell(bench[split][policy])} | "
                      f"{cell(bench[split]['random_equal_length_' + policy])} | {f} | "
                      f"{cell(oracle[split]['oracle'])} |")


def curves() -> None:
    print("\n| run | env steps | train NR ± CI95 | train steps | test NR ± CI95 | test steps |")
    print("|---" * 6 + "|")
    for run in sorted(p for p in HERE.iterdir() if (p / "benchmark.json").is_file()):
        for row in json.loads((run / "benchmark.json").read_text()).get("curve", []):
            tr, te = row["train"], row["test"]
            print(f"| {run.name} | {row['env_steps']} | {tr['node_recall']:.3f} ± "
                  f"{tr['ci95']:.3f} | {tr['mean_steps']:.2f} | {te['node_recall']:.3f} ± "
                  f"{te['ci95']:.3f} | {te['mean_steps']:.2f} |")


if __name__ == "__main__":
    main()
    curves()
