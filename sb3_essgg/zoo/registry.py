"""Every named learned agent, in one table: name → zoo algorithm and hyperparameter block.

A name is one configuration: algorithm, policy, extractor, wrappers, reward, ρ, training steps,
env setting (visibility rule, step cap) and the action mode its benchmark evaluates. Everything
that trains an agent by name reads it from here:

* ``hyperparams/<name>.py`` (one file per entry, ``hyperparams = registry_hyperparams(NAME)``)
  for ``python train.py --algo ALGO --env ESSGG-v0 --conf-file hyperparams/<name>.py``;
* ``essgg-train --agent NAME`` (:mod:`sb3_essgg.zoo.cli`), from any folder;
* the ablation runner's presets (``agents: [NAME, …]``), through :func:`agent_hyperparams`,
  which also applies a preset's vision mode and overrides.

Image stream: every entry is graph-only or map-only by default (``vision="none"``), so no
shipped config builds the ResNet18 feature cache unasked; ``agent_hyperparams(name,
vision="cached")`` (or a preset's ``vision: cached``) gives the cached-vision variant.

The explorers (:mod:`sb3_essgg.zoo.explorer`; SB3 PPO, egocentric memory map, map CNN,
recall reward ΔNode Recall + 0.1·Δ mean V − ρ) by what differs; the selected agent of each
benchmark of ``results/explorer`` (chosen on the train kitchens) is ``explorer_thesis``,
``explorer_strict`` and ``explorer_full``.
"""

from __future__ import annotations

import copy
import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from sb3_essgg import ENV_ID
from sb3_essgg.zoo.explorer import explorer_hyperparams
from sb3_essgg.zoo.graph_explorer import (
    SEGMENTED,
    graph_a2c_hyperparams,
    graph_explorer_hyperparams,
)
from sb3_essgg.zoo.sb3_algos import sb3_hyperparams
from sb3_essgg.zoo.thesis import thesis_hyperparams

Block = dict[str, Any]


@dataclass(frozen=True)
class AgentSpec:
    """One named learned agent.

    Attributes:
        name: the registry key (also ``hyperparams/<name>.py``).
        algo: the zoo algorithm (``--algo``).
        summary: one line saying what the agent is and what differs from its neighbours.
        block: builds the ``ESSGG-v0`` zoo block from the vision mode (``block(vision)``).
        deterministic: the action mode its benchmark evaluates (``--deterministic``).
    """

    name: str
    algo: str
    summary: str
    block: Callable[[str], Block]
    deterministic: bool = False


def _thesis(algo: str, sequence_model: str) -> Callable[[str], Block]:
    return functools.partial(thesis_hyperparams, algo, sequence_model)


def _sb3(algo: str, **kwargs: Any) -> Callable[[str], Block]:
    return functools.partial(sb3_hyperparams, algo, **kwargs)


def _explorer(**kwargs: Any) -> Callable[[str], Block]:
    def block(vision: str) -> Block:  # no image stream: the policy reads the memory map
        return explorer_hyperparams(**kwargs)[ENV_ID]

    return block


def _graph(build: Callable[..., Block], **kwargs: Any) -> Callable[[str], Block]:
    def block(vision: str) -> Block:  # graph-only by design: no image stream
        return build(**kwargs)

    return block


def _spec(name: str, algo: str, summary: str, block: Callable[[str], Block],
          deterministic: bool = False) -> tuple[str, AgentSpec]:
    return name, AgentSpec(name, algo, summary, block, deterministic)


STRICT = {"visibility_update": "once_per_position"}
#: graph_explorer_gssg's reading and update: the GSSG alone, 2 PPO epochs on one env's rollout
#: per minibatch, the one-call LSTM replay (the fast GSSG agents and the PPO ablation rungs).
GSSG_FAST = {"graphs": ("gssg",), "n_epochs": 2, "batch_envs": 1, "lstm_policy": SEGMENTED}
#: The DAgger phase of the ``*_dagger`` explorers (imitation/dagger.py): 40k expert-labelled
#: env steps in 4 rounds (β 1, 0.5, 0.25, 0.125), 8 cloning epochs a round, then the cloning
#: term decaying over 100k PPO steps.
DAGGER = {"dagger_states": 40_000, "dagger_iterations": 4, "dagger_beta": 0.5, "bc_epochs": 8,
          "imitation_coef": 1.0, "imitation_steps": 100_000, "imitation_batches": 8}

AGENTS: dict[str, AgentSpec] = dict([
    # -- the thesis's 2 × 2 ablation (6.5; Table 2 ρ / β, Table 8 sizes; zoo/thesis.py)
    _spec("a2c_lstm", "recurrent_a2c", "thesis A2C-LSTM, ρ 0.014, the thesis code's protocol: "
          "an update per episode, one softmax over 15 actions, 10,000 episodes",
          _thesis("recurrent_a2c", "lstm")),
    _spec("a2c_transformer", "recurrent_a2c", "thesis A2C-Transformer, ρ 0.013, as a2c_lstm",
          _thesis("recurrent_a2c", "transformer")),
    _spec("reinforce_lstm", "reinforce", "thesis REINFORCE-LSTM, ρ 0.071, returns normalised "
          "per episode, as a2c_lstm", _thesis("reinforce", "lstm")),
    _spec("reinforce_transformer", "reinforce",
          "thesis REINFORCE-Transformer, ρ 0.037, as reinforce_lstm",
          _thesis("reinforce", "transformer")),
    # -- SB3's own algorithms on the padded graphs (zoo/sb3_algos.py)
    _spec("a2c", "a2c", "SB3 A2C + ESSGGExtractor (HGT 256, MLP 2 × 512), ρ 0.014, 100k steps",
          _sb3("a2c")),
    _spec("a2c_graph", "a2c", "as a2c, smaller (HGT 128, MLP 2 × 256), 6k steps",
          _sb3("a2c", graph_hidden=128, width=256, n_timesteps=6000)),
    _spec("ppo", "ppo", "SB3 PPO + ESSGGExtractor, ρ 0.014, 100k steps", _sb3("ppo")),
    _spec("ppo_lstm", "ppo_lstm", "sb3-contrib RecurrentPPO, LSTM 2 × 512, ρ 0.014, 100k steps",
          _sb3("ppo_lstm")),
    _spec("graph_ppo_lstm_recall", "ppo_lstm",
          "graph agent: RecurrentPPO + ESSGGExtractor (HGT over LSSG / GSSG, no map) + LSTM "
          "2 × 512, the explorers' recall reward ρ 0.003, 100k steps (not benchmarked yet)",
          _sb3("ppo_lstm", recall_rho=0.003)),
    # -- graph explorers: HGT extractor + LSTM, RecurrentPPO, recall reward (zoo/graph_explorer.py)
    _spec("graph_explorer_ego", "ppo_lstm",
          "graph explorer, thesis setting: RecurrentPPO, HGT 64 over egocentric node features, "
          "LSTM 128, recall reward ρ 0.003, 200k steps",
          _graph(graph_explorer_hyperparams, node_frame="egocentric"), deterministic=True),
    _spec("graph_explorer_fast", "ppo_lstm",
          "as graph_explorer_ego with 2 PPO epochs on minibatches of 4 envs' rollouts and the "
          "one-call LSTM replay: about half the update work",
          _graph(graph_explorer_hyperparams, node_frame="egocentric", n_epochs=2, batch_envs=4,
                 lstm_policy=SEGMENTED), deterministic=True),
    _spec("graph_explorer_gssg", "ppo_lstm",
          "as graph_explorer_ego reading the GSSG alone (one HGT encoder), 2 PPO epochs on "
          "one env's rollout per minibatch (the same 16 gradient steps per update) and the "
          "one-call LSTM replay: about 0.4 of the map explorer's speed (seed 0 did not learn "
          "Stop within 200k)",
          _graph(graph_explorer_hyperparams, node_frame="egocentric", **GSSG_FAST),
          deterministic=True),
    _spec("graph_explorer_scalars", "ppo_lstm",
          "as graph_explorer_gssg at ρ 0.01 (its 3-seed preset graph_explorer_gssg_rho01) with "
          "the agent's own state beside the GSSG: last move succeeded, pose visited before, "
          "t / max_steps, GSSG counts (no map)",
          _graph(graph_explorer_hyperparams, node_frame="egocentric", **GSSG_FAST, rho=0.01,
                 with_scalars=True),
          deterministic=True),
    _spec("graph_explorer_places", "ppo_lstm",
          "as graph_explorer_scalars at ρ 0.006 with a third HGT encoder over the agent's "
          "place graph (cells stood on or failed to enter, walked and blocked edges)",
          _graph(graph_explorer_hyperparams, node_frame="egocentric", **GSSG_FAST, rho=0.006,
                 with_scalars=True,
                 places=True), deterministic=True),
    _spec("graph_explorer_gssg_e4", "ppo_lstm",
          "as graph_explorer_ego reading the GSSG alone, with ego's own update (4 PPO epochs "
          "on 2 envs' rollouts) and the one-call LSTM replay: the GSSG alone, separated from "
          "the 2-epoch update",
          _graph(graph_explorer_hyperparams, node_frame="egocentric", graphs=("gssg",),
                 lstm_policy=SEGMENTED), deterministic=True),
    _spec("graph_explorer_world", "ppo_lstm",
          "as graph_explorer_ego with the thesis's world-frame node features",
          _graph(graph_explorer_hyperparams, node_frame="world"), deterministic=True),
    _spec("graph_map_explorer", "ppo_lstm",
          "as graph_explorer_ego with the map explorer's memory map as a second input (map CNN "
          "beside the HGT encoders)",
          _graph(graph_explorer_hyperparams, node_frame="egocentric", with_map=True),
          deterministic=True),
    _spec("graph_map_explorer_fast", "ppo_lstm",
          "as graph_explorer_scalars at ρ 0.006 with the map explorer's memory map in place of "
          "the scalars (map CNN beside the GSSG encoder): graph_map_explorer on the fast GSSG "
          "update",
          _graph(graph_explorer_hyperparams, node_frame="egocentric", **GSSG_FAST, rho=0.006,
                 with_map=True),
          deterministic=True),
    # -- the rungs from the thesis agent to the graph explorer (preset graph_ablation)
    _spec("graph_a2c_lstm_small", "recurrent_a2c",
          "thesis A2C-LSTM (thesis reward ρ 0.014) at the graph explorers' sizes (HGT 64, LSTM "
          "128), 8 envs, 200k steps", _graph(graph_a2c_hyperparams, sequence_model="lstm")),
    _spec("graph_a2c_lstm_recall", "recurrent_a2c",
          "as graph_a2c_lstm_small on the recall reward ρ 0.01",
          _graph(graph_a2c_hyperparams, sequence_model="lstm", rho=0.01)),
    _spec("graph_a2c_transformer_recall", "recurrent_a2c",
          "as graph_a2c_lstm_recall with the causal Transformer (1 layer, d 128, 4 heads)",
          _graph(graph_a2c_hyperparams, sequence_model="transformer", rho=0.01)),
    _spec("graph_a2c_lstm_gssg", "recurrent_a2c",
          "as graph_a2c_lstm_recall reading the GSSG alone (one HGT encoder)",
          _graph(graph_a2c_hyperparams, sequence_model="lstm", rho=0.01, graphs=("gssg",))),
    _spec("graph_a2c_lstm_gssg_coefs", "recurrent_a2c",
          "as graph_a2c_lstm_gssg with PPO's entropy coefficient 0.01 (thesis 0.03) and "
          "normalised advantages",
          _graph(graph_a2c_hyperparams, sequence_model="lstm", rho=0.01, graphs=("gssg",),
                 ent_coef=0.01, normalize_advantage=True)),
    _spec("graph_a2c_gssg_ego", "recurrent_a2c",
          "as graph_a2c_lstm_gssg_coefs with egocentric node features: the node frame under A2C",
          _graph(graph_a2c_hyperparams, sequence_model="lstm", rho=0.01, graphs=("gssg",),
                 ent_coef=0.01, normalize_advantage=True, node_frame="egocentric")),
    _spec("graph_ppo_gssg_world", "ppo_lstm",
          "as graph_a2c_lstm_gssg_coefs trained by RecurrentPPO with graph_explorer_gssg's update "
          "(2 epochs, one env's rollout per minibatch), world-frame node features",
          _graph(graph_explorer_hyperparams, node_frame="world", **GSSG_FAST, rho=0.01),
          deterministic=True),
    _spec("graph_ppo_gssg_ego", "ppo_lstm",
          "as graph_ppo_gssg_world with egocentric node features: graph_explorer_gssg at "
          "ρ 0.01 under its own name",
          _graph(graph_explorer_hyperparams, node_frame="egocentric", **GSSG_FAST, rho=0.01),
          deterministic=True),
    _spec("graph_ppo_ego_nomem", "ppo",
          "as graph_ppo_gssg_ego without memory (SB3 PPO, feed-forward policy: the GSSG is "
          "its only memory)",
          _graph(graph_explorer_hyperparams, node_frame="egocentric", graphs=("gssg",),
                 n_epochs=2, batch_envs=1, rho=0.01, lstm=False), deterministic=True),
    # -- the explorers; the selected agent of each benchmark first
    _spec("explorer_thesis", "ppo",
          "selected, thesis setting (every_step, 40-step cap): ρ 0.003, 400k steps",
          _explorer(rho=0.003, n_timesteps=400_000), deterministic=True),
    _spec("explorer_strict", "ppo",
          "selected, strict setting (once_per_position, 40-step cap): ρ 0.003, 400k steps",
          _explorer(rho=0.003, n_timesteps=400_000, **STRICT)),
    _spec("explorer_full", "ppo", "selected, full coverage (200-step cap): ρ 0.001, 200k steps",
          _explorer(rho=0.001, n_timesteps=200_000, max_steps=200)),
    _spec("explorer_quick", "ppo",
          "quick start: explorer_thesis trained for 50k steps with 4 envs × 128 steps",
          _explorer(rho=0.003, n_timesteps=50_000, n_envs=4, n_steps=128),
          deterministic=True),
    # -- DAgger with the oracle expert before PPO (imitation/dagger.py)
    _spec("explorer_dagger", "dagger_ppo",
          "as explorer_thesis, the first 40k of its 400k steps DAgger with the oracle (4 rounds), "
          "then PPO with a decaying cloning term", _explorer(rho=0.003, n_timesteps=400_000,
                                                            dagger=DAGGER), deterministic=True),
    _spec("explorer_full_dagger", "dagger_ppo",
          "as explorer_full, the first 40k of its 200k steps DAgger with the oracle (4 rounds), "
          "then PPO with a decaying cloning term",
          _explorer(rho=0.001, n_timesteps=200_000, max_steps=200, dagger=DAGGER)),
    _spec("explorer_full_r24", "ppo",
          "as explorer_full with a ±6 m map (radius 24 cells instead of 16), so that the "
          "largest kitchens fit", _explorer(rho=0.001, n_timesteps=200_000, max_steps=200,
                                            radius=24)),
    _spec("explorer_rho002", "ppo", "thesis setting, ρ 0.002, 400k steps (not selected)",
          _explorer(rho=0.002, n_timesteps=400_000), deterministic=True),
    _spec("explorer_rho005", "ppo", "thesis setting, ρ 0.005, 600k steps (runs B, D)",
          _explorer(rho=0.005, n_timesteps=600_000)),
    _spec("explorer_rho01", "ppo", "thesis setting, ρ 0.01, 600k steps (run A)",
          _explorer(rho=0.01, n_timesteps=600_000)),
    _spec("explorer_d4", "ppo",
          "as explorer_rho005 on the 8 grid symmetries of the train kitchens, 400k (run C)",
          _explorer(rho=0.005, augment=True, n_timesteps=400_000)),
    _spec("explorer_thesis_reward", "ppo",
          "as explorer_rho005 with the env's thesis reward (eq. 17–19) instead, 300k (run E)",
          _explorer(reward="thesis", n_timesteps=300_000)),
    _spec("explorer_strict_rho005", "ppo",
          "strict setting, ρ 0.005, 300k steps (run F; not selected)",
          _explorer(rho=0.005, n_timesteps=300_000, **STRICT)),
])

#: Names used before the registry was the one source, with what they are called now.
RENAMED: dict[str, str] = {
    "explorer": "explorer_thesis (the selected agent, ρ 0.003), explorer_rho005 (the former "
                "hyperparams/explorer.py) or explorer_rho01 (the former registry entry)",
    "explorer_rho003": "explorer_thesis (thesis setting) or explorer_strict "
                       "(once_per_position)",
    "explorer_rho001": "explorer_full",
    "explorer_strict_rho003": "explorer_strict",
    "recurrent_a2c": "a2c_lstm",
    "recurrent_a2c_transformer": "a2c_transformer",
    "reinforce": "reinforce_lstm",
}

def agent_spec(name: str) -> AgentSpec:
    """The :class:`AgentSpec` of ``name``; ValueError saying what a renamed name is now, or
    listing the known names."""
    if name in AGENTS:
        return AGENTS[name]
    if name in RENAMED:
        raise ValueError(f"agent {name!r} was renamed: use {RENAMED[name]}")
    raise ValueError(f"unknown agent {name!r}: expected one of {sorted(AGENTS)}")


def _merge(base: Block, overrides: Block) -> Block:
    """``base`` with ``overrides`` applied recursively (dicts merge, other values replace). A
    dict ``env_wrapper`` override on a chain of wrappers (a list) merges into the chain's entries
    of those classes, so ``{env_wrapper: {RecallReward: {rho: 0.006}}}`` works whether the agent
    has one wrapper or several."""
    out = copy.deepcopy(base)
    for key, value in overrides.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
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
        out[i] = {name: _merge(own, kwargs) if isinstance(kwargs, dict) else kwargs}
    return out


def agent_hyperparams(name: str, vision: str = "none",
                      overrides: Block | None = None) -> Block:
    """The zoo block for ``ESSGG-v0`` of agent ``name``.

    :param name: a key of :data:`AGENTS`.
    :param vision: the extractor's image stream (``"none"``, ``"cached"``, ``"finetune"``);
        agents without an image stream ignore it.
    :param overrides: nested dict merged into the block, e.g. ``{"env_kwargs":
        {"visibility_update": "once_per_position"}, "policy_kwargs": {"hidden_dim": 64}}``.
    """
    spec = agent_spec(name)
    block = _merge(spec.block(vision), overrides or {})
    if spec.algo == "reinforce":  # actor-only policy: an override's critic head does not apply
        block["policy_kwargs"].get("net_arch", {}).pop("vf", None)
    return block


def registry_hyperparams(name: str) -> dict[str, Block]:
    """``{"ESSGG-v0": block}`` of entry ``name`` as shipped: the ``hyperparams`` of
    ``hyperparams/<name>.py`` and of ``essgg-train --agent NAME``."""
    return {ENV_ID: agent_hyperparams(name)}


def config_file_text(name: str) -> str:
    """The text of ``hyperparams/<name>.py``: a zoo config (``--conf-file``) that looks entry
    ``name`` up, so the values live only here."""
    spec = agent_spec(name)
    return (f'"""Registry entry ``{name}`` (what it is: ``sb3_essgg.zoo.registry.AGENTS``).\n\n'
            f"``python train.py --algo {spec.algo} --env {ENV_ID} --conf-file "
            f'hyperparams/{name}.py``\n"""\n\n'
            "from sb3_essgg.zoo.registry import registry_hyperparams\n\n"
            f'hyperparams = registry_hyperparams("{name}")\n')
