"""What one run of an experiment is, and its identity: the run's spec, its evaluation config,
and the hashes of its settings and of its tables (:mod:`.identity`).

The training settings (:meth:`RunSpec.train_settings`) are the agent's resolved zoo block, the
timesteps, the seed, the warm-start encoder's sha256 and the scene data fingerprint; the run's
settings add the evaluation config. Each evaluation table has its own hash
(:func:`table_hash`: the training hash, split, who, episodes, max_steps, scene sampling,
deterministic), and so have the learning-curve rows (:func:`curve_hash`).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, replace
from typing import Any

from sb3_essgg.experiments.identity import (
    as_plain,
    file_sha256,
    scene_data_fingerprint,
    settings_hash,
)
from sb3_essgg.scenes.visibility import visibility_of
from sb3_essgg.zoo.agent import AgentSpec, spec_hyperparams
from sb3_essgg.zoo.blocks import MONITOR_KWARGS
from sb3_essgg.zoo.registry import agent_spec

#: Torch threads of every run the runner executes (local workers, Ray tasks, the zoo's training):
#: one per core, so runs side by side do not oversubscribe the CPU.
WORKER_THREADS = 1


@dataclass(frozen=True)
class EvalConfig:
    """How runs and baselines are evaluated (thesis 7.2: 100 macro-episodes on FloorPlan13–15,
    stochastic policy)."""

    episodes: int = 100
    max_steps: int = 40
    splits: tuple[str, ...] = ("train", "test")
    deterministic: bool = False
    train_window: int = 200  # training episodes averaged for the train table (thesis)
    # "cycle": each kitchen once per round (100 macro-episodes); the same for every agent and
    # baseline, so that one seed gives them all the same episodes.
    scene_sampling: str = "cycle"
    plots: int = 2  # top-down trajectory PNGs of the first episodes of each agent and split
    # > 0: every checkpoint is also evaluated with this many episodes per split (learning
    # curve, sb3_essgg.experiments.curve)
    curve_episodes: int = 0


def visibility_tag(visibility: str) -> str:
    """Run-id suffix of the eq. 13–14 parameters: none for the default ``"thesis"``,
    ``"-vrec"`` for ``"recorded"`` (:mod:`sb3_essgg.scenes.visibility`)."""
    return "" if visibility == "thesis" else f"-v{visibility[:3]}"


def rule_of(record: dict[str, Any]) -> str:
    """The env setting a run or baseline record was measured on: its visibility rule, tagged
    ``-vrec`` where v had the recorded parameters (a record without ``visibility`` predates the
    thesis default, so it was measured on the recorded ones)."""
    return record["visibility_update"] + visibility_tag(visibility_of(record))


#: The report's statement of the env's visibility parameters (see :func:`rule_of`).
VISIBILITY_NOTE = ("Visibility v (eq. 13–14): the thesis's parameters (σ 1.0, c_base 3.5 m) on "
                   "every kitchen, except where a rule is tagged `-vrec`: the recorded values "
                   "(FloorPlan1–12 at σ 1.5, c_base 2.9 m), on which every figure before the "
                   "thesis default was measured.")


@dataclass(frozen=True)
class RunSpec:
    """One training run: agent × seed × visibility rule (× warm start) on the eq. 13–14
    parameters ``visibility`` (``"thesis"`` or ``"recorded"``, train and evaluation alike)."""

    agent: str
    seed: int
    visibility_update: str
    timesteps: int
    vision: str = "cached"
    overrides: dict[str, Any] = field(default_factory=dict, hash=False, compare=False)
    warm_start: str | None = None
    save_freq: int = 10_000
    eval: EvalConfig = EvalConfig()
    visibility: str = "thesis"
    # A budget in training episodes (the thesis: 1000 macro-episodes = 10,000); ``timesteps``
    # then only caps the run. None: ``timesteps`` is the budget.
    episodes: int | None = None
    # The agent as its preset resolved it (a study's own arm, knobs the preset set); None:
    # the registry agent or shipped arm of that name.
    arm: AgentSpec | None = field(default=None, hash=False, compare=False)

    def agent_spec(self) -> AgentSpec:
        """What the run trains: :attr:`arm`, else the agent of that name."""
        return self.arm if self.arm is not None else agent_spec(self.agent)

    @property
    def run_id(self) -> str:
        tag = "-im" if self.warm_start else ""
        return (f"{self.agent}-{self.visibility_update}{visibility_tag(self.visibility)}{tag}"
                f"-s{self.seed}")

    def block_overrides(self) -> dict[str, Any]:
        """The overrides merged into the agent's block
        (:func:`~sb3_essgg.zoo.agent.spec_hyperparams`)."""
        over: dict[str, Any] = json.loads(json.dumps(self.overrides))  # deep copy
        env = over.setdefault("env_kwargs", {})
        env["visibility_update"] = self.visibility_update
        env["visibility"] = self.visibility
        over["monitor_kwargs"] = MONITOR_KWARGS  # the thesis block has it; a tuple for Monitor
        if self.warm_start:
            pk = over.setdefault("policy_kwargs", {})
            pk.setdefault("features_extractor_kwargs", {})["pretrained_encoder"] = \
                self.warm_start
        return over

    def train_settings(self) -> dict[str, Any]:
        """What the trained model depends on (hashed into the run's identity)."""
        settings = {
            "agent": self.agent, "algo": self.agent_spec().algo,
            "hyperparams": spec_hyperparams(self.agent_spec(), self.vision,
                                            self.block_overrides()),
            "timesteps": self.timesteps, "seed": self.seed,
            "warm_start_sha256": file_sha256(self.warm_start) if self.warm_start else None,
            "scene_data": scene_data_fingerprint()}
        if self.episodes is not None:  # only when set: step-budget runs keep their hashes
            settings["episodes"] = self.episodes
        return as_plain(settings)

    def settings(self) -> dict[str, Any]:
        """The training settings and the evaluation config: what ``result.json`` holds."""
        return {"train": self.train_settings(), "eval": as_plain(asdict(self.eval))}


class RunSettingsError(ValueError):
    """A run folder that holds training with other settings than the run asked for."""


def table_hash(owner: str, split: str, who: str, ev: EvalConfig, deterministic: bool) -> str:
    """The identity of one evaluation table: what it was played from (``owner``: the training
    hash, or the shared baselines' hash) and how."""
    return settings_hash({"owner": owner, "split": split, "who": who, "episodes": ev.episodes,
                          "max_steps": ev.max_steps, "scene_sampling": ev.scene_sampling,
                          "deterministic": deterministic})


def curve_hash(spec: RunSpec, trained: str) -> str:
    """The identity of the run's ``curve.csv`` rows (the training hash ``trained``, the curve
    episodes and the evaluation settings)."""
    ev = spec.eval
    return table_hash(trained, "all", "curve", replace(ev, episodes=ev.curve_episodes),
                      ev.deterministic)
