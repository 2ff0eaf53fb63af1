"""The frame the graph encoders read node positions in: the world (thesis) or the agent's own.

``ESSGG-v0``'s padded graphs carry each node's position in the world frame and its
visibility (``{g}_node_features``: x, y, z in m, V in [0, 1]; :mod:`sb3_essgg.envs.observation`).
A policy that reads world coordinates must also work out where it stands; with
``node_frame="egocentric"`` the :class:`~sb3_essgg.features.extractor.ESSGGExtractor` gives its
encoders, per node, where the object lies *from the agent* instead (:data:`EGOCENTRIC_FEATURES`):

=============  =================================================================================
``ahead``      metres along the agent's heading (negative: behind it)
``right``      metres to its right
``distance``   metres on the floor plane, √(ahead² + right²)
``sin_bearing`` / ``cos_bearing``  the direction, right / ahead over distance ((0, 1) at distance 0)
``height``     y (m, world frame: the floor plane is the same for every pose)
``visibility`` V (the LSSG: v of the current view; the GSSG: the aggregated V of eq. 15)
``underseen``  how much V still lacks to count as seen: max(0, 1 − V / 0.8)
=============  =================================================================================

Computed in torch from the observation's ``pose`` (x, z, sin and cos of the heading; heading 0
looks along +z and +x is on its right), so it works on any batch the policy sees.
"""

from __future__ import annotations

import torch

NODE_FRAMES = ("world", "egocentric")
EGOCENTRIC_FEATURES = ("ahead", "right", "distance", "sin_bearing", "cos_bearing", "height",
                       "visibility", "underseen")
#: World-frame input columns (``sb3_essgg.envs.observation.NODE_FEATURES``).
WORLD_FEATURES = 4
SEEN = 0.8  # V at which an object counts as seen (thesis 6.3.2)


def node_feature_count(node_frame: str) -> int:
    """Per-node float features the encoders get in ``node_frame``."""
    if node_frame not in NODE_FRAMES:
        raise ValueError(f"node_frame={node_frame!r}: expected one of {NODE_FRAMES}")
    return WORLD_FEATURES if node_frame == "world" else len(EGOCENTRIC_FEATURES)


def egocentric_node_features(node_features: torch.Tensor, pose: torch.Tensor,
                             seen: float = SEEN) -> torch.Tensor:
    """World-frame node features → the agent's frame.

    Args:
        node_features: (B, N, 4) float: x, y, z (m, world frame), visibility.
        pose: (B, 4) float: the agent's x, z (m), sin and cos of its heading.
        seen: V at which an object counts as seen.

    Returns:
        (B, N, 8) float, the columns of :data:`EGOCENTRIC_FEATURES`. Padding rows are
        transformed too; the encoders ignore them by their mask.
    """
    if node_features.shape[-1] != WORLD_FEATURES or pose.shape[-1] != 4:
        raise ValueError(f"egocentric_node_features: expected node_features (B, N, 4) and pose "
                         f"(B, 4), got {tuple(node_features.shape)} and {tuple(pose.shape)}")
    x, y, z, vis = node_features.unbind(-1)
    px, pz, sin_h, cos_h = (c.unsqueeze(-1) for c in pose.unbind(-1))
    dx, dz = x - px, z - pz
    ahead = dx * sin_h + dz * cos_h
    right = dx * cos_h - dz * sin_h
    distance = torch.sqrt(ahead * ahead + right * right)
    safe = distance.clamp_min(1e-6)
    at_agent = distance < 1e-6
    sin_b = torch.where(at_agent, torch.zeros_like(right), right / safe)
    cos_b = torch.where(at_agent, torch.ones_like(ahead), ahead / safe)
    underseen = (1.0 - vis / seen).clamp_min(0.0)
    return torch.stack([ahead, right, distance, sin_b, cos_b, y, vis, underseen], dim=-1)
