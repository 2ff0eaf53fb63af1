"""``ESSGGExtractor``: the thesis's multi-modal feature encoder (6.2.1) as an SB3 extractor.

Per step, from the ``ESSGG-v0`` Dict observation (as preprocessed by SB3: Boxes as float,
``last_action`` one-hot, ``rgb`` scaled to [0, 1] by the policy's ``normalize_images``):

* vision — torchvision ResNet18 without its head + a linear projection → ``vision_dim`` (512);
  ImageNet-normalised input; ``vision="finetune"`` (trained end to end, thesis), ``"frozen"``
  (backbone fixed and in eval mode), ``"cached"`` (frozen features precomputed per pose and
  served as ``rgb_features`` by :class:`~sb3_essgg.features.vision_cache.CachedVisionWrapper`:
  only the projection runs) or ``"none"`` (no image stream; the env may then drop ``rgb`` with
  ``observe_rgb=False``);
* last action — a learned embedding of the 16 values (START included) → ``action_dim`` (32),
  applied to SB3's one-hot encoding (a bias-free linear layer on a one-hot *is* an embedding);
* LSSG and GSSG — two :class:`GraphEncoder` with separate weights → 2·``graph_hidden`` each
  (``graphs=("gssg",)``: the GSSG alone, one encoder, half the graph work);
* optionally the place graph (``"places"`` in ``graphs``: the cells the agent stood on or
  failed to enter, :class:`~sb3_essgg.envs.place_graph.PlaceGraph`) through a third encoder
  of its own node and relation types → 2·``graph_hidden``;
* optionally (``scalars=True``) the agent's own state beside them: the ``scalars`` vector of
  :class:`~sb3_essgg.envs.explorer_obs.ExplorerObservation` (K = 22: t / max_steps, GSSG
  counts, whether the last move succeeded, whether the pose was visited before, the last
  action one-hot), passed through as it is.

``features_dim`` = 512 + 32 + 512 + 512 = 1568 with the thesis sizes (1056 without vision).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable

import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from sb3_essgg.envs.observation import GRAPH_KEYS
from sb3_essgg.envs.place_graph import PLACE_RELATIONS, PLACE_TYPES
from sb3_essgg.envs.place_graph import PREFIX as PLACES
from sb3_essgg.features.encoder_file import load_pretrained_encoder
from sb3_essgg.features.graph_encoder import GraphEncoder
from sb3_essgg.features.node_frame import egocentric_node_features, node_feature_count

VISION_MODES = ("finetune", "frozen", "cached", "none")
GRAPHS = ("lssg", "gssg")  # the scene graphs (the thesis's two), in the output order
ALL_GRAPHS = (*GRAPHS, PLACES)  # with the agent's place graph (envs/place_graph.py)
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
RESNET18_FILE = "resnet18-f37072fd.pth"  # torchvision's ImageNet weights, in the torch cache


def imagenet_normalize(images: torch.Tensor) -> torch.Tensor:
    """(B, 3, H, W) in [0, 1] → normalised with the ImageNet channel statistics."""
    mean = images.new_tensor(IMAGENET_MEAN).view(1, 3, 1, 1)
    std = images.new_tensor(IMAGENET_STD).view(1, 3, 1, 1)
    return (images - mean) / std


def imagenet_weights_file(weights: str | os.PathLike | None = None) -> str | None:
    """The ResNet18 ImageNet weights to load: ``weights`` (must exist) or torchvision's file in
    the torch hub cache; ``None`` (with one warning) when neither exists — nothing is
    downloaded."""
    if weights is not None:
        if not os.path.isfile(weights):
            raise FileNotFoundError(f"vision_weights={str(weights)!r} does not exist")
        return str(weights)
    path = os.path.join(torch.hub.get_dir(), "checkpoints", RESNET18_FILE)
    if os.path.isfile(path):
        return path
    warnings.warn(f"ResNet18 ImageNet weights not found at {path}; using random "
                  "initialisation (pass vision_weights=PATH to load them)", stacklevel=3)
    return None


def resnet18_backbone(weights_file: str | None = None) -> nn.Module:
    """ResNet18 without its classification head, (B, 3, H, W) → (B, 512); weights from
    ``weights_file`` (a state-dict file, see :func:`imagenet_weights_file`) or random."""
    from torchvision.models import resnet18

    net = resnet18(weights=None)
    if weights_file is not None:
        net.load_state_dict(torch.load(weights_file, map_location="cpu", weights_only=True))
    net.fc = nn.Identity()
    return net


class ESSGGExtractor(BaseFeaturesExtractor):
    """SB3 features extractor for ``ESSGG-v0`` observations → (B, features_dim).

    :param observation_space: the env's Dict space (``lssg_*``, ``gssg_*``, ``last_action``,
        ``pose``, and ``rgb`` or ``rgb_features`` when vision is used).
    :param vision: the image stream: ``"finetune"`` (ResNet18 trained end to end; thesis),
        ``"frozen"`` (backbone fixed, BatchNorm in eval mode), ``"cached"`` (frozen features
        served per pose by ``CachedVisionWrapper``; only the projection is learned) or
        ``"none"`` (no image stream).
    :param vision_weights: file of ResNet18 ImageNet weights; default: torchvision's file in
        the torch cache if present, else random initialisation with a warning.
    :param vision_dim: width of the image projection (thesis 512).
    :param action_dim: width of the last-action embedding (thesis 32).
    :param graph_hidden: HGT width of each graph encoder; each graph gives 2·graph_hidden
        (node and edge pooling; thesis 256 → 512 per graph).
    :param graph_heads: HGT attention heads (4; the thesis does not give it).
    :param graph_layers: HGT layers per graph encoder (2; the thesis does not give it).
    :param pretrained_encoder: an ``encoder.pt`` (:mod:`sb3_essgg.features.encoder_file`)
        loaded into this extractor (strict: the architecture kwargs must match).
    :param keep_loaded_weights: while True, :meth:`apply` (which SB3's ``ortho_init`` uses to
        re-initialise the extractor) skips the modules whose weights were loaded from a file
        (the whole extractor with ``pretrained_encoder``, the backbone with ImageNet weights;
        see :attr:`loaded_from`). False: ``apply`` reaches every module, as in torch.
    :param acting_memo: inside an acting scope (one rollout collection, see
        :func:`~sb3_essgg.features.state_memo.acting_memo`; no gradients, < 32 envs) both graph
        encoders reuse the vectors of graphs met earlier in the scope, and the GSSG encoder
        also computes only the node states not met (the same features to float rounding).
        Outside a scope, or False: every call computes everything. ``None``: on in the world
        frame, off in the egocentric one, where every move or turn changes every node's
        features, so the memo rarely serves and its lookups cost more than they save (acting
        forward of ``graph_explorer_fast``, 8 envs: 1.26–1.44 s without, 1.52–1.75 s with it
        for 64 steps).
    :param node_frame: the frame of the node positions the graph encoders read: ``"world"``
        (x, y, z, V as observed; thesis) or ``"egocentric"`` (ahead, right, distance, bearing,
        height, V and the under-seen amount 1 − V/0.8 relative to the agent's ``pose``,
        :mod:`~sb3_essgg.features.node_frame`).
    :param dedupe: the graph encoders' equal-node classes in batches with gradients (and large
        no-grad batches; :class:`~sb3_essgg.features.graph_encoder.GraphEncoder`). ``None``:
        on in the world frame, off in the egocentric one, whose node features change with
        every move: its update minibatches hold no equal nodes to share, and finding none cost
        10–25 % of a ``graph_explorer_ego`` minibatch (0.24–0.33 → 0.23 s, same outputs).
    :param graphs: the graphs encoded, each by its own encoder, in the order LSSG, GSSG,
        places: both scene graphs (thesis), or ``("gssg",)`` / ``("lssg",)`` for one alone —
        the other's observation keys are then not read, and ``features_dim`` has
        2·``graph_hidden`` less; ``"places"`` adds the place graph of an env in
        :class:`~sb3_essgg.envs.place_graph.PlaceGraph` (2·``graph_hidden`` more).
    :param scalars: also append the observation's ``scalars`` (B, K) unchanged (no map: a
        ``map`` key is not read), for an env in ``ExplorerObservation(keep_graphs=True)``;
        ``features_dim`` grows by K.
    """

    def __init__(self, observation_space: spaces.Dict, vision: str = "finetune",
                 vision_weights: str | None = None, vision_dim: int = 512,
                 action_dim: int = 32, graph_hidden: int = 256, graph_heads: int = 4,
                 graph_layers: int = 2, pretrained_encoder: str | None = None,
                 keep_loaded_weights: bool = True, acting_memo: bool | None = None,
                 node_frame: str = "world", dedupe: bool | None = None,
                 graphs: tuple[str, ...] | list[str] = GRAPHS, scalars: bool = False) -> None:
        if vision not in VISION_MODES:
            raise ValueError(f"vision={vision!r}: expected one of {VISION_MODES}")
        graphs = tuple(graphs)
        if not graphs or len(set(graphs)) != len(graphs) or not set(graphs) <= set(ALL_GRAPHS):
            raise ValueError(f"graphs={graphs!r}: expected a non-empty subset of {ALL_GRAPHS} "
                             "without repeats")
        if PLACES in graphs and f"{PLACES}_node_types" not in observation_space.spaces:
            raise ValueError(f"graphs={graphs!r} needs the {PLACES!r} graph's observation keys: "
                             "wrap the env in sb3_essgg.envs.place_graph.PlaceGraph")
        needs = "rgb_features" if vision == "cached" else "rgb"
        if vision != "none" and needs not in observation_space.spaces:
            hint = ("wrap the env in sb3_essgg.features.vision_cache.CachedVisionWrapper"
                    if vision == "cached" else "create the env with observe_rgb=True")
            raise ValueError(f"vision={vision!r} needs the {needs!r} observation: {hint}, or "
                             "use vision='none'")
        if scalars and "scalars" not in observation_space.spaces:
            raise ValueError("scalars=True needs the 'scalars' observation: wrap the env in "
                             "sb3_essgg.envs.explorer_obs.ExplorerObservation(keep_graphs=True)")
        n_scalars = observation_space["scalars"].shape[0] if scalars else 0
        n_actions = observation_space["last_action"].n
        n_node_features = node_feature_count(node_frame)
        dim = (action_dim + len(graphs) * 2 * graph_hidden + n_scalars
               + (vision_dim if vision != "none" else 0))
        super().__init__(observation_space, features_dim=dim)
        self.vision = vision
        self.graphs = tuple(g for g in ALL_GRAPHS if g in graphs)  # fixed order: LSSG, GSSG, places
        self.node_frame = node_frame
        self.scalars = bool(scalars)
        self.keep_loaded_weights = bool(keep_loaded_weights)
        #: submodule name ("" = the whole extractor) → the file its weights were loaded from.
        self.loaded_from: dict[str, str] = {}
        if vision in ("finetune", "frozen"):
            weights_file = imagenet_weights_file(vision_weights)
            self.backbone = resnet18_backbone(weights_file)
            if weights_file is not None:
                self.loaded_from["backbone"] = weights_file
            if vision == "frozen":
                self.backbone.requires_grad_(False)
        if vision != "none":
            self.vision_proj = nn.Linear(512, vision_dim)
        self.action_embedding = nn.Linear(n_actions, action_dim, bias=False)
        if dedupe is None:
            dedupe = node_frame == "world"
        if acting_memo is None:
            acting_memo = node_frame == "world"
        # the node-state memo pays on the GSSG only (its steps share most nodes)
        if "lssg" in self.graphs:
            self.lssg = GraphEncoder(graph_hidden, graph_heads, graph_layers,
                                     node_features=n_node_features, dedupe=dedupe,
                                     reuse_graphs=acting_memo)
        if "gssg" in self.graphs:
            self.gssg = GraphEncoder(graph_hidden, graph_heads, graph_layers,
                                     node_features=n_node_features, dedupe=dedupe,
                                     reuse_graphs=acting_memo, reuse_states=acting_memo)
        if PLACES in self.graphs:
            self.places = GraphEncoder(graph_hidden, graph_heads, graph_layers,
                                       n_types=len(PLACE_TYPES), n_relations=len(PLACE_RELATIONS),
                                       node_features=n_node_features, dedupe=dedupe,
                                       reuse_graphs=acting_memo)
        self.pretrained_encoder = pretrained_encoder
        if pretrained_encoder is not None:  # imitation warm start (thesis 6.4.2)
            load_pretrained_encoder(self, pretrained_encoder, dict(
                vision=vision, vision_dim=vision_dim, action_dim=action_dim,
                graph_hidden=graph_hidden, graph_heads=graph_heads, graph_layers=graph_layers,
                node_frame=node_frame))
            self.loaded_from = {"": str(pretrained_encoder)}

    def apply(self, fn: Callable[[nn.Module], None]) -> ESSGGExtractor:
        """``nn.Module.apply``, except that modules in :attr:`loaded_from` are skipped while
        ``keep_loaded_weights`` is on (SB3's ortho_init would overwrite loaded weights)."""
        if not self.keep_loaded_weights or not self.loaded_from:
            return super().apply(fn)
        if "" in self.loaded_from:
            return self
        for name, child in self.named_children():
            if name not in self.loaded_from:
                child.apply(fn)
        fn(self)
        return self

    def train(self, mode: bool = True) -> ESSGGExtractor:
        super().train(mode)
        if self.vision == "frozen":
            self.backbone.eval()  # frozen also means fixed BatchNorm statistics
        return self

    def forward(self, observations: dict[str, torch.Tensor]) -> torch.Tensor:
        parts = []
        if self.vision == "cached":
            parts.append(self.vision_proj(observations["rgb_features"]))
        elif self.vision != "none":
            img = imagenet_normalize(observations["rgb"])
            with torch.set_grad_enabled(self.vision == "finetune" and torch.is_grad_enabled()):
                feats = self.backbone(img)
            parts.append(self.vision_proj(feats))
        # SB3 one-hot encodes Discrete; rollout buffers give (B, 1, 16), predict (B, 16).
        batch = observations["pose"].shape[0]
        parts.append(self.action_embedding(observations["last_action"].float().reshape(batch, -1)))
        for name in self.graphs:
            enc = getattr(self, name)
            graph = [observations[f"{name}_{k}"] for k in GRAPH_KEYS]
            if self.node_frame == "egocentric":
                graph[1] = egocentric_node_features(graph[1].float(), observations["pose"])
            parts.append(enc(*graph))
        if self.scalars:
            parts.append(observations["scalars"].float().reshape(batch, -1))
        return torch.cat(parts, dim=1)
