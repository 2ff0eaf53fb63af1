"""The rl-zoo hyperparameters of the graph explorers (the ``graph_explorer_*`` registry entries).

A graph explorer reads the scene graphs only through the
:class:`~sb3_essgg.features.ESSGGExtractor`'s HGT encoders (no memory map, no image stream) and
keeps its memory in an LSTM: sb3-contrib ``RecurrentPPO`` (the zoo's ``ppo_lstm``) with the
map explorers' recall reward (:class:`~sb3_essgg.envs.explorer_reward.RecallReward`) and their
PPO values (:mod:`sb3_essgg.zoo.explorer`: lr 3e-4, entropy 0.01, value weight 0.5, 4 epochs),
sized to train at 60–190 env steps per second on one CPU thread, by the machine's load (HGT
width 64, one HGT layer, LSTM 1 × 128, actor and critic 128; the thesis sizes train at 13–16;
docs/graph-explorer.md).

What the entries vary is named by the arguments: the node frame (world coordinates as in the
thesis, or egocentric ones, :mod:`~sb3_essgg.features.node_frame`), memory (``lstm=False``:
SB3 PPO without a sequence core), the map explorer's memory map as a second input
(``with_map``: :class:`~sb3_essgg.features.graph_map.GraphMapExtractor`), ρ, the training
length and the update's work (``n_epochs``, ``batch_envs``; ``lstm_policy`` :data:`SEGMENTED`
replays each minibatch's LSTM in one call, same outputs).

:func:`graph_a2c_hyperparams` gives the rungs between the thesis agent and a graph explorer:
the thesis's A2C with its sequence policy (LSTM or causal Transformer), at the graph
explorers' sizes, with the thesis reward or the recall reward.
"""

from __future__ import annotations

import copy
from typing import Any

from sb3_essgg.features import ESSGGExtractor
from sb3_essgg.features.extractor import GRAPHS, PLACES
from sb3_essgg.features.graph_map import GraphMapExtractor
from sb3_essgg.zoo.blocks import MONITOR_KWARGS, SB3_CALLBACKS, env_kwargs
from sb3_essgg.zoo.explorer import EXPLORER_PPO, OBS_WRAPPER, check_reward, recall_reward
from sb3_essgg.zoo.thesis import thesis_hyperparams

#: The graph explorers' sizes: HGT width and layers, the memory core's width.
SMALL = {"graph_hidden": 64, "graph_layers": 1, "width": 128}
#: RecurrentPPO's LSTM policy with a one-call training replay (same outputs).
SEGMENTED = "sb3_essgg.policies.recurrent_ppo.SegmentedLstmPolicy"
#: The wrapper that adds the place graph (no arguments).
PLACE_WRAPPER = "sb3_essgg.envs.place_graph.PlaceGraph"


def graph_explorer_hyperparams(node_frame: str = "egocentric", rho: float = 0.003,
                               beta: float = 0.1, n_timesteps: int = 200_000,
                               graph_hidden: int = SMALL["graph_hidden"],
                               graph_layers: int = SMALL["graph_layers"],
                               lstm_hidden: int = SMALL["width"], width: int = SMALL["width"],
                               n_envs: int = 8,
                               n_steps: int = 64, max_steps: int = 40,
                               visibility_update: str = "every_step", lstm: bool = True,
                               with_map: bool = False, n_epochs: int = EXPLORER_PPO["n_epochs"],
                               batch_envs: int = 2, lstm_policy: str = "MultiInputLstmPolicy",
                               graphs: tuple[str, ...] = GRAPHS,
                               with_scalars: bool = False,
                               places: bool = False, free_space: bool = False
                               ) -> dict[str, Any]:
    """The zoo block for ``ESSGG-v0`` (``--algo ppo_lstm``; ``--algo ppo`` without memory).

    Args:
        node_frame: ``"world"`` or ``"egocentric"`` node features for the HGT encoders.
        rho / beta: :class:`RecallReward`'s per-step cost and mean-visibility weight.
        n_timesteps: the zoo's default training length (``-n`` replaces it).
        graph_hidden / graph_layers: HGT width and layers of each graph encoder.
        lstm_hidden / width: the LSTM's width (one layer, actor and critic have their own)
            and the ``[width]`` actor and critic heads after it.
        n_envs / n_steps: ``n_envs × n_steps`` env steps per PPO update.
        n_epochs / batch_envs: PPO epochs per update, on minibatches of ``batch_envs`` envs'
            rollouts (``batch_size = batch_envs · n_steps``).
        lstm_policy: the RecurrentPPO policy: sb3-contrib's ``MultiInputLstmPolicy``, or
            :data:`SEGMENTED` (the same policy with its training replay in one LSTM call per
            minibatch, :mod:`sb3_essgg.policies.recurrent_ppo`).
        graphs: the scene graphs the HGT encoders read (``ESSGGExtractor(graphs=...)``):
            both, or ``("gssg",)`` for the GSSG alone (one encoder: half the graph work).
        max_steps / visibility_update: the env setting (step cap, visibility rule).
        lstm: False for SB3 PPO's feed-forward ``MultiInputPolicy`` (the memory ablation):
            the policy then sees only the current graphs (the GSSG is its memory).
        with_map: also give the policy the map explorer's egocentric memory map and scalars
            (``ExplorerObservation(keep_graphs=True)``, radius 16, view depth 6) through the
            ``MapEncoder`` beside the HGT encoders.
        with_scalars: give the graph extractor the agent's own state without any map: the
            ``scalars`` of ``ExplorerObservation(keep_graphs=True)`` (last move succeeded,
            pose visited before, t / max_steps, GSSG counts, last action), appended to its
            features (``ESSGGExtractor(scalars=True)``). The wrapper runs at radius 1 and view
            depth 0, the least map it keeps; the extractor does not read it.
        free_space: with ``with_map`` or ``with_scalars``, the map wrapper's floor-level range
            sensor (:class:`~sb3_essgg.envs.explorer_obs.ExplorerObservation`
            ``free_space``): the map's free-floor and frontier channels, and the frontier
            count among the scalars (the scalars-only wrapper then senses over a view depth
            of 6 cells instead of 0).
        places: also encode the agent's place graph (the cells it stood on or failed to
            enter, :class:`~sb3_essgg.envs.place_graph.PlaceGraph`, the innermost wrapper)
            with a third HGT encoder: where it has been, in graph form.
    """
    if with_map and with_scalars:
        raise ValueError("with_map=True already gives the policy the scalars (through the "
                         "MapEncoder); with_scalars is for the graph-only extractor")
    if free_space and not (with_map or with_scalars):
        raise ValueError("free_space=True needs with_map or with_scalars: the range sensor's "
                         "input reaches the policy through the map or the scalars")
    sensor = {"free_space": True} if free_space else {}  # only when set: hashes stay
    memory = {"lstm_hidden_size": lstm_hidden, "n_lstm_layers": 1} if lstm else {}
    graph_kwargs = {"vision": "none", "graph_hidden": graph_hidden,
                    "graph_layers": graph_layers, "node_frame": node_frame}
    graphs = (*graphs, PLACES) if places else tuple(graphs)
    if graphs != GRAPHS:  # only when set: the existing entries' settings stay as they are
        graph_kwargs["graphs"] = list(graphs)
    if with_scalars:
        graph_kwargs["scalars"] = True
    extractor: dict[str, Any] = {"features_extractor_class": ESSGGExtractor,
                                 "features_extractor_kwargs": graph_kwargs}
    wrappers: list[Any] = [recall_reward(rho, beta)]
    if with_map:
        extractor = {"features_extractor_class": GraphMapExtractor,
                     "features_extractor_kwargs": {"graph_kwargs": graph_kwargs}}
        wrappers.insert(0, {OBS_WRAPPER: {"radius": 16, "view_depth": 6, "keep_graphs": True,
                                          **sensor}})
    if with_scalars:
        depth = 6 if free_space else 0
        wrappers.insert(0, {OBS_WRAPPER: {"radius": 1, "view_depth": depth, "keep_graphs": True,
                                          **sensor}})
    if places:
        wrappers.insert(0, PLACE_WRAPPER)
    return {
        "policy": lstm_policy if lstm else "MultiInputPolicy",
        "n_timesteps": n_timesteps,
        "n_envs": n_envs,
        "n_steps": n_steps,
        "batch_size": batch_envs * n_steps,
        **EXPLORER_PPO,
        "n_epochs": n_epochs,
        "policy_kwargs": {
            **extractor,
            **memory,
            "net_arch": {"pi": [width], "vf": [width]},
        },
        "env_kwargs": env_kwargs(max_steps=max_steps, visibility_update=visibility_update),
        "env_wrapper": wrappers[0] if len(wrappers) == 1 else wrappers,
        "callback": SB3_CALLBACKS,  # the acting memo opens per rollout
        "monitor_kwargs": MONITOR_KWARGS,
    }


def graph_a2c_hyperparams(sequence_model: str = "lstm", reward: str = "thesis",
                          rho: float | None = None,
                          n_timesteps: int = 200_000, n_envs: int = 8,
                          graphs: tuple[str, ...] = GRAPHS, ent_coef: float | None = None,
                          normalize_advantage: bool = False,
                          node_frame: str | None = None) -> dict[str, Any]:
    """The thesis A2C agent with SB3-style n-step updates
    (:func:`~sb3_essgg.zoo.thesis.thesis_hyperparams` with ``protocol="sb3"``: RecurrentA2C,
    sequence policy, Table 2 / Table 8 values, graph-only) at the graph explorers' sizes
    (:data:`SMALL`: HGT 64 × 1 layer, one core layer of 128, trunk and heads 128) and ``n_envs``
    envs (``--algo recurrent_a2c``).

    Args:
        sequence_model: ``"lstm"`` or ``"transformer"`` (4 heads, feed-forward 128).
        reward / rho: ``"thesis"``: the env's reward (eq. 17–19) with step penalty ρ (None:
            Table 2's); ``"recall"``: the recall reward with per-step cost ρ instead.
        n_timesteps / n_envs: training length and envs (the thesis: 266k, 1).
        graphs: the scene graphs the HGT encoders read, as in
            :func:`graph_explorer_hyperparams` (the thesis: both).
        ent_coef / normalize_advantage: None keeps the thesis's β_ent (0.03); advantages
            normalised per update as PPO does (the thesis: not).
        node_frame: None keeps the extractor's default (the thesis's world frame);
            ``"egocentric"`` as in :func:`graph_explorer_hyperparams`.
    """
    check_reward(reward)
    if reward == "recall" and rho is None:
        raise ValueError("reward='recall' needs its per-step cost rho")
    block = copy.deepcopy(thesis_hyperparams(
        "recurrent_a2c", sequence_model, vision="none", protocol="sb3",
        rho=rho if reward == "thesis" else None))
    width = SMALL["width"]
    block["policy_kwargs"].update(hidden_dim=width, n_layers=1, ff_dim=width,
                                  trunk_arch=[width], net_arch={"pi": [width], "vf": [width]})
    block["policy_kwargs"]["features_extractor_kwargs"].update(
        graph_hidden=SMALL["graph_hidden"], graph_layers=SMALL["graph_layers"])
    if tuple(graphs) != GRAPHS:
        block["policy_kwargs"]["features_extractor_kwargs"]["graphs"] = list(graphs)
    if node_frame is not None:  # only when set: the existing entries' settings stay as they are
        block["policy_kwargs"]["features_extractor_kwargs"]["node_frame"] = node_frame
    block.update(n_timesteps=n_timesteps, n_envs=n_envs)
    if ent_coef is not None:
        block["ent_coef"] = ent_coef
    if normalize_advantage:
        block["normalize_advantage"] = True
    if reward == "recall":
        block["env_wrapper"] = recall_reward(rho)
    return block
