"""The shared no-learning baselines of an experiment: one folder per (visibility rule, seed).

``OUT/baselines/<run_id>/`` holds ``<split>_<who>.csv`` episode tables of the never-stopping
random walk (``random40``), spin-then-walk (``spin``) and the oracle expert (``oracle``) on every
evaluation split, each with the hash of its settings (:mod:`.identity`), and ``done.json``,
written last, with the folder's settings, hash and the hash of every table. A folder is
finished when ``done.json`` has this spec's hash and every table is current; otherwise the
missing, unreadable or stale tables are played again (the others are kept).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from sb3_essgg.experiments.episodes import ensure_table, tables_current
from sb3_essgg.experiments.evaluation import play_baseline
from sb3_essgg.experiments.identity import as_plain, scene_data_fingerprint, settings_hash
from sb3_essgg.experiments.specs import EvalConfig, table_hash, visibility_tag
from sb3_essgg.io import atomic_write_json, read_json

WHO = ("random40", "spin", "oracle")


@dataclass(frozen=True)
class BaselineSpec:
    """The no-learning references of one (visibility rule, seed): never-stopping random walk,
    spin-then-walk and the oracle expert, on every evaluation split."""

    seed: int
    visibility_update: str
    eval: EvalConfig = EvalConfig()
    visibility: str = "thesis"

    @property
    def run_id(self) -> str:
        return f"baselines-{self.visibility_update}{visibility_tag(self.visibility)}-s{self.seed}"

    def owner_hash(self) -> str:
        """What every table of the folder is played from (seed, rule, visibility parameters,
        scene data)."""
        return settings_hash({"baselines": self.run_id, "seed": self.seed,
                              "visibility_update": self.visibility_update,
                              "visibility": self.visibility,
                              "scene_data": scene_data_fingerprint()})

    def tables(self) -> dict[str, str]:
        """{table file: its settings hash} of every split × baseline (policies draw no
        deterministic/stochastic switch, so that setting is not part of them)."""
        owner = self.owner_hash()
        return {f"{split}_{who}.csv": table_hash(owner, split, who, self.eval, False)
                for split in self.eval.splits for who in WHO}

    def settings(self) -> dict[str, Any]:
        """What ``done.json`` records and hashes."""
        return {"owner": self.owner_hash(), "tables": self.tables()}


def execute_baselines(spec: BaselineSpec, out: Path) -> dict[str, Any]:
    """Play the shared baselines (tables under ``OUT/baselines/<run_id>/``) unless done."""
    from sb3_essgg.agents.random_walk import RandomWalkAgent, SpinThenRandomWalkAgent
    from sb3_essgg.expert import ExpertAgent

    folder = out / "baselines" / spec.run_id
    settings = spec.settings()
    tables = settings["tables"]
    done = folder / "done.json"
    ev = spec.eval
    if done.is_file():
        old = read_json(done, "baselines record", "delete it and rerun to check the tables")
        if old.get("hash") == settings_hash(settings) and tables_current(folder, tables,
                                                                         ev.episodes):
            return {"run": spec.run_id, "status": "skipped"}
    makers = {"random40": lambda _: RandomWalkAgent(stop_prob=0.0, seed=spec.seed),
              "spin": lambda _: SpinThenRandomWalkAgent(seed=spec.seed),
              "oracle": lambda env: ExpertAgent(env, seed=spec.seed)}  # it reads the env
    for name, h in tables.items():
        split, who = name[:-4].split("_", 1)
        ensure_table(folder / name, h, ev.episodes, lambda s=split, m=makers[who]:
                     play_baseline(m, s, ev, spec.visibility_update, spec.seed, ev.episodes,
                                   visibility=spec.visibility))
    atomic_write_json(done, {"run": spec.run_id, **as_plain(asdict(spec)), "settings": settings,
                             "hash": settings_hash(settings), "tables": tables})
    return {"run": spec.run_id, "status": "done"}
