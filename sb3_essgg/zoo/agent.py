"""What a named agent is: an :class:`AgentSpec` (zoo algorithm, a builder of its
hyperparameter block and the builder's knobs), the builders, and how overrides merge into a
block. The registry (:mod:`~sb3_essgg.zoo.registry`) and the studies' arms
(:mod:`~sb3_essgg.zoo.arms`) are tables of these."""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from sb3_essgg import ENV_ID
from sb3_essgg.zoo.explorer import explorer_hyperparams
from sb3_essgg.zoo.graph_explorer import graph_a2c_hyperparams, graph_explorer_hyperparams
from sb3_essgg.zoo.sb3_algos import sb3_hyperparams
from sb3_essgg.zoo.thesis import thesis_hyperparams

Block = dict[str, Any]


def _thesis(algo: str, vision: str, **knobs: Any) -> Block:
    return thesis_hyperparams(algo, vision=vision, **knobs)


def _sb3(algo: str, vision: str, **knobs: Any) -> Block:
    return sb3_hyperparams(algo, vision=vision, **knobs)


def _explorer(algo: str, vision: str, **knobs: Any) -> Block:
    return explorer_hyperparams(**knobs)[ENV_ID]  # no image stream: the map is the input


def _graph_explorer(algo: str, vision: str, **knobs: Any) -> Block:
    return graph_explorer_hyperparams(**knobs)  # graph-only by design: no image stream


def _graph_a2c(algo: str, vision: str, **knobs: Any) -> Block:
    return graph_a2c_hyperparams(**knobs)


#: The zoo-block builders an agent names, each ``build(algo, vision, **knobs) → block``:
#: ``thesis`` (:mod:`~sb3_essgg.zoo.thesis`), ``sb3`` (:mod:`~sb3_essgg.zoo.sb3_algos`),
#: ``explorer`` (:mod:`~sb3_essgg.zoo.explorer`), ``graph_explorer`` and ``graph_a2c``
#: (:mod:`~sb3_essgg.zoo.graph_explorer`).
BUILDERS: dict[str, Callable[..., Block]] = {
    "thesis": _thesis, "sb3": _sb3, "explorer": _explorer,
    "graph_explorer": _graph_explorer, "graph_a2c": _graph_a2c}


@dataclass(frozen=True)
class AgentSpec:
    """One named learned agent (a registry entry or a study's arm).

    Attributes:
        name: the registry key (also ``hyperparams/<name>.py``) or the arm's name.
        algo: the zoo algorithm (``--algo``).
        summary: one line: what the agent is, when to pick it.
        builder: a key of :data:`BUILDERS`.
        knobs: the builder's keyword arguments (``rho``, ``n_timesteps``, …).
        deterministic: the action mode its benchmark evaluates (``--deterministic``).
        report: where its measured figures are (a results folder), or "".
    """

    name: str
    algo: str
    summary: str
    builder: str
    knobs: dict[str, Any] = field(default_factory=dict, hash=False)
    deterministic: bool = False
    report: str = ""

    def block(self, vision: str = "none") -> Block:
        """The agent's zoo block for ``ESSGG-v0`` with image stream ``vision``; ValueError
        naming the agent for an unknown builder or knob."""
        if self.builder not in BUILDERS:
            raise ValueError(f"agent {self.name!r}: builder {self.builder!r}, expected one of "
                             f"{sorted(BUILDERS)}")
        try:
            return BUILDERS[self.builder](self.algo, vision, **copy.deepcopy(self.knobs))
        except TypeError as err:  # an unknown knob
            raise ValueError(f"agent {self.name!r}: builder {self.builder!r}: {err}") from err


def merge_block(base: Block, overrides: Block) -> Block:
    """``base`` with ``overrides`` applied recursively (dicts merge, other values replace). A
    dict ``env_wrapper`` override on a chain of wrappers (a list) merges into the chain's entries
    of those classes, so ``{env_wrapper: {RecallReward: {rho: 0.006}}}`` works whether the agent
    has one wrapper or several."""
    out = copy.deepcopy(base)
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merge_block(out[key], value)
        elif key == "env_wrapper" and isinstance(value, dict) and isinstance(out.get(key), list):
            out[key] = _merge_wrappers(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _merge_wrappers(chain: list[Any], overrides: Block) -> list[Any]:
    """The wrapper ``chain`` (entries ``"Class"`` or ``{"Class": kwargs}``) with each class of
    ``overrides`` merged into its entry; ValueError naming a class the chain does not hold."""
    names = [entry if isinstance(entry, str) else next(iter(entry)) for entry in chain]
    out = list(chain)
    for name, kwargs in overrides.items():
        if name not in names:
            raise ValueError(f"env_wrapper override {name!r}: the agent's wrappers are {names}")
        i = names.index(name)
        own = {} if isinstance(chain[i], str) else chain[i][name] or {}
        out[i] = {name: merge_block(own, kwargs) if isinstance(kwargs, dict) else kwargs}
    return out


def spec_hyperparams(spec: AgentSpec, vision: str = "none",
                     overrides: Block | None = None) -> Block:
    """The zoo block for ``ESSGG-v0`` of ``spec`` with image stream ``vision`` and the nested
    ``overrides`` merged in (:func:`merge_block`)."""
    block = merge_block(spec.block(vision), overrides or {})
    if spec.algo == "reinforce":  # actor-only policy: an override's critic head does not apply
        block["policy_kwargs"].get("net_arch", {}).pop("vf", None)
    return block
