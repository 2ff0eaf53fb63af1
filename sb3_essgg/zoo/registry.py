"""The agents a user picks, in one table: name → zoo algorithm, hyperparameter builder and its
knobs.

A name is one configuration: algorithm, policy, extractor, wrappers, reward, ρ, training steps,
env setting (visibility rule, step cap) and the action mode its benchmark evaluates. Everything
that trains an agent by name reads it from here:

* ``hyperparams/<name>.py`` (one file per entry, ``hyperparams = registry_hyperparams(NAME)``)
  for ``python train.py --algo ALGO --env ESSGG-v0 --conf-file hyperparams/<name>.py``;
* ``essgg train --agent NAME`` (:mod:`sb3_essgg.zoo.cli`), from any folder;
* the ablation runner's presets (``agents: [NAME, …]``), through :func:`agent_hyperparams`,
  which also applies a preset's vision mode and overrides.

An agent is a builder of :data:`BUILDERS` and the knobs it is called with (``rho``, ``reward``,
``n_timesteps``, …). The arms of single studies (ablation rungs, ρ sweeps) are not entries:
a study file (preset) names a base agent and the knobs each arm changes
(:mod:`sb3_essgg.zoo.arms`); :func:`agent_spec` finds the arms of the shipped studies by name
too, so every earlier name still resolves to the same settings.

Image stream: every entry is graph-only or map-only by default (``vision="none"``), so no
shipped config builds the ResNet18 feature cache unasked; ``agent_hyperparams(name,
vision="cached")`` (or a preset's ``vision: cached``) gives the cached-vision variant.
"""

from __future__ import annotations

from sb3_essgg import ENV_ID
from sb3_essgg.zoo.agent import AgentSpec, Block, spec_hyperparams
from sb3_essgg.zoo.arms import shipped_arms
from sb3_essgg.zoo.graph_explorer import SEGMENTED

STRICT = {"visibility_update": "once_per_position"}
#: The graph explorers' fast GSSG reading and update: the GSSG alone, 2 PPO epochs on one
#: env's rollout per minibatch, the one-call LSTM replay.
GSSG_FAST = {"node_frame": "egocentric", "graphs": ["gssg"], "n_epochs": 2, "batch_envs": 1,
             "lstm_policy": SEGMENTED}
#: The DAgger phase of the ``*_dagger`` explorers (dagger_ppo/dagger_ppo.py): 40k expert-labelled
#: env steps in 4 rounds (β 1, 0.5, 0.25, 0.125), 8 cloning epochs a round, then the cloning
#: term decaying over 100k PPO steps.
DAGGER = {"dagger_states": 40_000, "dagger_iterations": 4, "dagger_beta": 0.5, "bc_epochs": 8,
          "imitation_coef": 1.0, "imitation_steps": 100_000, "imitation_batches": 8}

THESIS_REPORT = "results/ablation-thesis"
EXPLORER_REPORT = "results/explorer"
GRAPH_REPORT = "results/graph-explorer"


def _entries(*specs: AgentSpec) -> dict[str, AgentSpec]:
    return {spec.name: spec for spec in specs}


AGENTS: dict[str, AgentSpec] = _entries(
    # -- the thesis's 2 × 2 ablation (6.5; Table 2 ρ / β, Table 8 sizes; zoo/thesis.py)
    AgentSpec("a2c_lstm", "recurrent_a2c",
              "start here to reproduce the thesis: A2C-LSTM, ρ 0.014, the thesis code's "
              "protocol (an update per episode, one softmax over 15 actions, 10,000 episodes)",
              "thesis", {"sequence_model": "lstm"}, report=THESIS_REPORT),
    AgentSpec("a2c_transformer", "recurrent_a2c", "thesis A2C-Transformer, ρ 0.013, as a2c_lstm",
              "thesis", {"sequence_model": "transformer"}, report=THESIS_REPORT),
    AgentSpec("reinforce_lstm", "reinforce", "thesis REINFORCE-LSTM, ρ 0.071, returns "
              "normalised per episode, as a2c_lstm", "thesis", {"sequence_model": "lstm"},
              report=THESIS_REPORT),
    AgentSpec("reinforce_transformer", "reinforce",
              "thesis REINFORCE-Transformer, ρ 0.037, as reinforce_lstm", "thesis",
              {"sequence_model": "transformer"}, report=THESIS_REPORT),
    # -- SB3's own algorithms on the padded graphs (zoo/sb3_algos.py)
    AgentSpec("a2c", "a2c", "SB3 A2C + ESSGGExtractor (HGT 256, MLP 2 × 512), thesis reward "
              "ρ 0.014, 100k steps: the plain SB3 baseline", "sb3"),
    AgentSpec("a2c_graph", "a2c", "as a2c, smaller (HGT 128, MLP 2 × 256), 6k steps: a graph "
              "agent trained in minutes", "sb3",
              {"graph_hidden": 128, "width": 256, "n_timesteps": 6000}),
    AgentSpec("ppo", "ppo", "SB3 PPO + ESSGGExtractor, ρ 0.014, 100k steps", "sb3"),
    AgentSpec("ppo_lstm", "ppo_lstm", "sb3-contrib RecurrentPPO, LSTM 2 × 512, ρ 0.014, 100k "
              "steps", "sb3"),
    # -- the explorers (zoo/explorer.py): the selected agent of each benchmark
    AgentSpec("explorer_thesis", "ppo",
              "best map explorer, thesis setting (every_step, 40-step cap): PPO on an "
              "egocentric map, recall reward ρ 0.003, 400k steps", "explorer",
              {"rho": 0.003, "n_timesteps": 400_000}, deterministic=True,
              report=EXPLORER_REPORT),
    AgentSpec("explorer_strict", "ppo",
              "best map explorer, strict setting (once_per_position, 40-step cap): ρ 0.003, "
              "400k steps", "explorer", {"rho": 0.003, "n_timesteps": 400_000, **STRICT},
              report=EXPLORER_REPORT),
    AgentSpec("explorer_full", "ppo", "best map explorer, full coverage (200-step cap): "
              "ρ 0.001, 200k steps", "explorer",
              {"rho": 0.001, "n_timesteps": 200_000, "max_steps": 200}, report=EXPLORER_REPORT),
    AgentSpec("explorer_quick", "ppo",
              "start here: explorer_thesis trained for 50k steps with 4 envs × 128 steps "
              "(the quick start, minutes)", "explorer",
              {"rho": 0.003, "n_timesteps": 50_000, "n_envs": 4, "n_steps": 128},
              deterministic=True, report=EXPLORER_REPORT),
    # -- DAgger with the oracle expert before PPO (dagger_ppo/dagger_ppo.py)
    AgentSpec("explorer_dagger", "dagger_ppo",
              "as explorer_thesis, the first 40k of its 400k steps DAgger with the oracle "
              "(4 rounds), then PPO with a decaying cloning term", "explorer",
              {"rho": 0.003, "n_timesteps": 400_000, "dagger": DAGGER}, deterministic=True,
              report=EXPLORER_REPORT),
    # -- graph explorers: HGT extractor + LSTM, RecurrentPPO, recall reward (zoo/graph_explorer.py)
    AgentSpec("graph_explorer_scalars", "ppo_lstm",
              "best graph agent (no map): RecurrentPPO, HGT 64 over the GSSG in the agent's "
              "frame, LSTM 128, the agent's own state as scalars, recall reward ρ 0.006, "
              "200k steps", "graph_explorer",
              {**GSSG_FAST, "rho": 0.006, "with_scalars": True}, deterministic=True,
              report=GRAPH_REPORT),
    AgentSpec("graph_map_explorer_fast", "ppo_lstm",
              "graph + map agent: as graph_explorer_scalars with the map explorer's memory map "
              "in place of the scalars (map CNN beside the GSSG encoder)", "graph_explorer",
              {**GSSG_FAST, "rho": 0.006, "with_map": True}, deterministic=True,
              report=GRAPH_REPORT),
)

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
    """The :class:`AgentSpec` of ``name``: a registry agent, else an arm of a shipped study
    (:func:`~sb3_essgg.zoo.arms.shipped_arms`); ValueError saying what a renamed name is now,
    or listing the known names."""
    if name in AGENTS:
        return AGENTS[name]
    arms = shipped_arms(AGENTS)
    if name in arms:
        return arms[name]
    if name in RENAMED:
        raise ValueError(f"agent {name!r} was renamed: use {RENAMED[name]}")
    raise ValueError(f"unknown agent {name!r}: expected a registry agent {sorted(AGENTS)} or "
                     f"an arm of a shipped study {sorted(arms)}")


def agent_hyperparams(name: str, vision: str = "none",
                      overrides: Block | None = None) -> Block:
    """The zoo block for ``ESSGG-v0`` of agent ``name`` (:func:`agent_spec`).

    :param name: a key of :data:`AGENTS` or an arm of a shipped study.
    :param vision: the extractor's image stream (``"none"``, ``"cached"``, ``"finetune"``);
        agents without an image stream ignore it.
    :param overrides: nested dict merged into the block, e.g. ``{"env_kwargs":
        {"visibility_update": "once_per_position"}, "policy_kwargs": {"hidden_dim": 64}}``.
    """
    return spec_hyperparams(agent_spec(name), vision, overrides)


def registry_hyperparams(name: str) -> dict[str, Block]:
    """``{"ESSGG-v0": block}`` of entry ``name`` as shipped: the ``hyperparams`` of
    ``hyperparams/<name>.py`` and of ``essgg train --agent NAME``."""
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
