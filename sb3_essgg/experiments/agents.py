"""The learned agents an experiment can train, by name, as rl-zoo hyperparameter blocks.

Every run of an experiment trains through the same zoo code path as ``train.py``: the runner
writes a tiny ``conf.py`` into the run's folder that calls :func:`agent_hyperparams`, and passes
it with ``--conf-file``. So each checkpoint is a zoo run that ``python -m sb3_essgg.evaluate``
and ``enjoy.py`` accept.

The four thesis agents (6.5, Table 2 ρ / β, Table 8 sizes; :mod:`sb3_essgg.zoo.thesis`) and
the explorers of :mod:`sb3_essgg.zoo.explorer` (``explorer``: ρ 0.01 per step in the recall
reward; ``explorer_rho005``: ρ 0.005, ``explorer_rho003``: ρ 0.003, ``explorer_rho002``:
ρ 0.002, ``explorer_rho001``: ρ 0.001 for the 200-step full-coverage setting, where Stop
should come only when nothing is left to find):

=====================  ===============  ==========================
name                   zoo algorithm    sequence model
=====================  ===============  ==========================
``a2c_lstm``           recurrent_a2c    LSTM
``a2c_transformer``    recurrent_a2c    Transformer
``reinforce_lstm``     reinforce        LSTM
``reinforce_transformer``  reinforce    Transformer
=====================  ===============  ==========================
"""

from __future__ import annotations

import copy
import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from sb3_essgg.zoo.thesis import thesis_hyperparams


@dataclass(frozen=True)
class AgentSpec:
    """One named learned agent: its zoo algorithm and the function building its zoo block
    from the vision mode (``block(vision) -> dict``)."""

    name: str
    algo: str
    block: Callable[[str], dict[str, Any]]


def _thesis(algo: str, sequence_model: str) -> Callable[[str], dict[str, Any]]:
    return functools.partial(thesis_hyperparams, algo, sequence_model)


def _explorer(**kwargs: Any) -> Callable[[str], dict[str, Any]]:
    def block(vision: str) -> dict[str, Any]:  # graph/vision streams are not used: a map CNN
        from sb3_essgg.zoo.explorer import explorer_hyperparams

        return explorer_hyperparams(**kwargs)["ESSGG-v0"]

    return block


AGENTS: dict[str, AgentSpec] = {
    "a2c_lstm": AgentSpec("a2c_lstm", "recurrent_a2c", _thesis("recurrent_a2c", "lstm")),
    "a2c_transformer": AgentSpec("a2c_transformer", "recurrent_a2c",
                                 _thesis("recurrent_a2c", "transformer")),
    "reinforce_lstm": AgentSpec("reinforce_lstm", "reinforce", _thesis("reinforce", "lstm")),
    "reinforce_transformer": AgentSpec("reinforce_transformer", "reinforce",
                                       _thesis("reinforce", "transformer")),
    # issue 14: SB3 PPO + egocentric memory map + map CNN + recall reward (zoo/explorer.py)
    "explorer": AgentSpec("explorer", "ppo", _explorer(rho=0.01)),
    "explorer_rho005": AgentSpec("explorer_rho005", "ppo", _explorer(rho=0.005)),
    "explorer_rho003": AgentSpec("explorer_rho003", "ppo", _explorer(rho=0.003)),
    "explorer_rho002": AgentSpec("explorer_rho002", "ppo", _explorer(rho=0.002)),
    "explorer_rho001": AgentSpec("explorer_rho001", "ppo", _explorer(rho=0.001)),
}


def agent_spec(name: str) -> AgentSpec:
    """The :class:`AgentSpec` of ``name``; ValueError listing the known names otherwise."""
    if name not in AGENTS:
        raise ValueError(f"unknown agent {name!r}: expected one of {sorted(AGENTS)}")
    return AGENTS[name]


def _merge(base: dict[str, Any], overrides: dict[str, Any]) -> dict[str, Any]:
    """``base`` with ``overrides`` applied recursively (dicts merge, other values replace)."""
    out = copy.deepcopy(base)
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def agent_hyperparams(name: str, vision: str = "cached",
                      overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """The zoo block for ``ESSGG-v0`` of agent ``name``.

    :param name: a key of :data:`AGENTS`.
    :param vision: the extractor's image stream (``"cached"``, ``"none"``, ``"finetune"``);
        agents without an image stream ignore it.
    :param overrides: nested dict merged into the block, e.g. ``{"env_kwargs":
        {"visibility_update": "once_per_position"}, "policy_kwargs": {"hidden_dim": 64}}``.
    """
    spec = agent_spec(name)
    block = _merge(spec.block(vision), overrides or {})
    if spec.algo == "reinforce":  # actor-only policy: an override's critic head does not apply
        block["policy_kwargs"].get("net_arch", {}).pop("vf", None)
    return block
