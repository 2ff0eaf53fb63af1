"""Graph encoder and ESSGGExtractor: batching, padding, empty graphs, SB3 round trip."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import A2C
from stable_baselines3.common.preprocessing import preprocess_obs
from torch_geometric.nn import HGTConv

import sb3_essgg  # noqa: F401
from sb3_essgg.envs.observation import GRAPH_KEYS
from sb3_essgg.features import ESSGGExtractor, FastHGTConv, GraphEncoder


def _observations(n: int = 8) -> tuple[gym.Env, list[dict]]:
    env = gym.make("ESSGG-v0", scenes="FloorPlan1", observe_rgb=False)
    obs, _ = env.reset(seed=0, options={"pose": (-1.0, 1.0, 0)})  # one object, no edges
    out = [obs]
    for a in [(1, 2), (1, 2), (0, 2), (1, 0), (2, 1), (1, 2), (0, 1)][: n - 1]:
        obs, *_ = env.step(np.array(a))
        out.append(obs)
    return env, out


def _graph_batch(obs_list: list[dict], prefix: str) -> list[torch.Tensor]:
    return [torch.as_tensor(np.stack([o[f"{prefix}_{k}"] for o in obs_list])).float()
            for k in GRAPH_KEYS]


def _hgt_pair(meta: tuple, channels: int = 32) -> tuple[HGTConv, FastHGTConv]:
    torch.manual_seed(0)
    ref, fast = HGTConv(channels, channels, meta, heads=4), FastHGTConv(channels, channels,
                                                                         meta, heads=4)
    for p in ref.parameters():
        torch.nn.init.normal_(p)
    fast.load_state_dict(ref.state_dict())
    return ref, fast


def _grads(module: torch.nn.Module) -> dict[str, torch.Tensor]:
    return {n: p.grad.clone() for n, p in module.named_parameters() if p.grad is not None}


def test_fast_hgt_equals_pyg_hgt_outputs_and_gradients():
    meta = (["o"], [("o", f"r{i}", "o") for i in range(5)])
    ref, fast = _hgt_pair(meta)
    x = torch.randn(30, 32, requires_grad=True)
    edges = {("o", f"r{i}", "o"): torch.randint(0, 30, (2, 25)) for i in (0, 3, 4)}
    outs, grads = [], []
    for conv in (ref, fast):
        out = conv({"o": x}, edges)["o"]
        (out * torch.linspace(-1, 1, out.numel()).view_as(out)).sum().backward()
        outs.append(out.detach())
        grads.append({**_grads(conv), "x": x.grad.clone()})
        x.grad = None
    torch.testing.assert_close(outs[1], outs[0], atol=1e-5, rtol=1e-5)
    assert grads[0].keys() == grads[1].keys() and len(grads[0]) > 5
    for name in grads[0]:
        torch.testing.assert_close(grads[1][name], grads[0][name], atol=1e-4, rtol=1e-4,
                                   msg=name)
    # The grouped fast path (one node type, edges grouped by type) is the same layer.
    ei = torch.cat(list(edges.values()), 1)
    grouped = fast.forward_grouped(x, ei, [0, 3, 4], [25, 25, 25])
    torch.testing.assert_close(grouped, outs[1], atol=1e-6, rtol=1e-6)
    other = {k: v.flip(0) for k, v in edges.items()}
    assert (fast({"o": x}, other)["o"] - outs[1]).abs().max() > 1e-3  # edges matter


def test_fast_hgt_equals_pyg_hgt_with_two_node_types():
    meta = (["a", "b"], [("a", "to", "b"), ("b", "to", "a"), ("b", "self", "b")])
    ref, fast = _hgt_pair(meta)
    x = {"a": torch.randn(7, 32), "b": torch.randn(11, 32)}
    edges = {("a", "to", "b"): torch.stack([torch.randint(0, 7, (9,)),
                                            torch.randint(0, 11, (9,))]),
             ("b", "to", "a"): torch.stack([torch.randint(0, 11, (6,)),
                                            torch.randint(0, 7, (6,))]),
             ("b", "self", "b"): torch.randint(0, 11, (2, 8))}
    want, got = ref(x, edges), fast(x, edges)
    assert want.keys() == got.keys() == {"a", "b"}
    for t in want:
        torch.testing.assert_close(got[t], want[t], atol=1e-5, rtol=1e-5)


def test_fast_hgt_acting_path_equals_training_path_across_fused_adam_updates():
    meta = (["o"], [("o", f"r{i}", "o") for i in range(4)])
    _, fast = _hgt_pair(meta)
    x, ei = torch.randn(12, 32), torch.randint(0, 12, (2, 20))
    args = (x, ei, [1, 2], [12, 8])
    with torch.no_grad():
        before = fast.forward_grouped(*args)
    torch.testing.assert_close(before, fast.forward_grouped(*args).detach())
    # Fused Adam updates in place without bumping tensor versions: nothing may be cached.
    opt = torch.optim.Adam(fast.parameters(), lr=0.1, fused=True)
    fast.forward_grouped(*args).square().sum().backward()
    opt.step()
    with torch.no_grad():
        after = fast.forward_grouped(*args)
    torch.testing.assert_close(after, fast.forward_grouped(*args).detach())
    assert (after - before).abs().max() > 1e-3


def test_edge_vectors_equal_projection_of_the_concatenation():
    torch.manual_seed(0)
    enc = GraphEncoder(hidden=16, heads=2)
    x, rel = torch.randn(9, 16), torch.randint(0, enc.n_relations, (14,))
    edges = torch.randint(0, 9, (2, 14))
    want = enc.edge_proj(torch.cat([enc.relation_embedding(rel), x[edges[0]], x[edges[1]]], -1))
    torch.testing.assert_close(enc._edge_vectors(x, edges, rel), want, atol=1e-6, rtol=1e-5)


def test_batched_equals_per_sample_and_padding_is_ignored():
    torch.manual_seed(0)
    _, obs = _observations()
    enc = GraphEncoder(hidden=64, heads=4).eval()
    with torch.no_grad():
        for g in ("lssg", "gssg"):
            batched = enc(*_graph_batch(obs, g))
            single = torch.cat([enc(*_graph_batch([o], g)) for o in obs])
            torch.testing.assert_close(batched, single, atol=1e-5, rtol=1e-5)
            enc.graphs_per_pass = 3  # slices of 3 graphs: the same vectors
            torch.testing.assert_close(enc(*_graph_batch(obs, g)), batched, atol=1e-6,
                                       rtol=1e-6)
            enc.graphs_per_pass = 100
            noisy = []
            for o in obs:  # garbage in every padded slot must not change anything
                o = {k: v.copy() for k, v in o.items()}
                k, m = int(o[f"{g}_node_mask"].sum()), int(o[f"{g}_edge_mask"].sum())
                o[f"{g}_node_types"][k:] = 7
                o[f"{g}_node_features"][k:] = 3.0
                o[f"{g}_edge_index"][:, m:] = np.arange(o[f"{g}_edge_index"].shape[1] - m) % 5
                o[f"{g}_edge_types"][m:] = 2
                noisy.append(o)
            torch.testing.assert_close(enc(*_graph_batch(noisy, g)), batched, atol=1e-5,
                                       rtol=1e-5)
    assert batched.shape == (len(obs), 128)
    assert not torch.allclose(batched[0], batched[-1])


def test_empty_graphs_give_defined_vectors():
    _, obs = _observations(2)
    empty = {k: np.zeros_like(v) for k, v in obs[0].items()}
    enc = GraphEncoder(hidden=32, heads=4)
    out = enc(*_graph_batch([empty, obs[1], empty], "gssg"))
    assert torch.isfinite(out).all() and out[0].abs().sum() == 0
    out.sum().backward()  # gradients flow through the non-empty sample
    assert all(torch.isfinite(p.grad).all() for p in enc.parameters() if p.grad is not None)


@pytest.mark.filterwarnings("ignore:ResNet18 ImageNet weights")
def test_extractor_dimensions_and_modes():
    env = gym.make("ESSGG-v0", scenes="FloorPlan1", image_size=64, observe_rgb=True)
    space = env.observation_space
    obs, _ = env.reset(seed=0)
    batch = preprocess_obs({k: torch.as_tensor(np.asarray(v))[None] for k, v in obs.items()},
                           space)
    full = ESSGGExtractor(space)
    assert full.features_dim == 1568 and full(batch).shape == (1, 1568)
    frozen = ESSGGExtractor(space, vision="frozen").train()
    assert not frozen.backbone.training and not any(
        p.requires_grad for p in frozen.backbone.parameters())
    none = ESSGGExtractor(space, vision="none", graph_hidden=64)
    assert none.features_dim == 32 + 4 * 64
    with pytest.raises(ValueError, match="vision"):
        ESSGGExtractor(space, vision="blind")
    with pytest.raises(FileNotFoundError, match="vision_weights"):
        ESSGGExtractor(space, vision_weights="/no/such/resnet.pth")
    with pytest.warns(UserWarning, match="random initialisation"):
        ESSGGExtractor(space, vision="frozen")


def test_a2c_updates_saves_and_reloads_identically(tmp_path):
    kwargs = {"scenes": ["FloorPlan4"], "observe_rgb": False}
    env = gym.make("ESSGG-v0", **kwargs)
    model = A2C("MultiInputPolicy", env, n_steps=8, seed=0, device="cpu",
                policy_kwargs={"features_extractor_class": ESSGGExtractor,
                               "features_extractor_kwargs": {"vision": "none",
                                                             "graph_hidden": 32}})
    before = {k: v.clone() for k, v in model.policy.state_dict().items()}
    model.learn(64)
    assert model.num_timesteps == 64 and model._n_updates == 8
    # the gradient steps reached the graph encoders, not only the heads
    after = model.policy.state_dict()
    changed = {k.split(".")[1] for k in before if not torch.equal(before[k], after[k])
               and k.startswith("features_extractor.")}
    assert {"lssg", "gssg", "action_embedding"} <= changed, changed
    model.save(tmp_path / "a2c.zip")
    loaded = A2C.load(tmp_path / "a2c.zip", env=gym.make("ESSGG-v0", **kwargs), device="cpu")
    _, obs = _observations(5)
    obs = [{k: v for k, v in o.items()} for o in obs]
    for o in obs:
        a1, _ = model.predict(o, deterministic=True)
        a2, _ = loaded.predict(o, deterministic=True)
        np.testing.assert_array_equal(a1, a2)


def test_sb3_ortho_init_keeps_imagenet_backbone(tmp_path):
    """SB3's ortho_init re-initialises the extractor's Linear/Conv layers; loaded ResNet weights
    must survive it while the rest is initialised as SB3 intends."""
    from torchvision.models import resnet18

    torch.manual_seed(3)
    weights = tmp_path / "resnet18.pth"
    torch.save(resnet18(weights=None).state_dict(), weights)
    env = gym.make("ESSGG-v0", scenes="FloorPlan4", image_size=64, observe_rgb=True)
    model = A2C("MultiInputPolicy", env, n_steps=4, device="cpu", seed=0, policy_kwargs={
        "features_extractor_class": ESSGGExtractor,
        "features_extractor_kwargs": {"vision": "frozen", "vision_weights": str(weights),
                                      "graph_hidden": 16}})
    ext = model.policy.features_extractor
    saved = torch.load(weights, weights_only=True)
    for key, value in ext.backbone.state_dict().items():
        if key in saved:
            torch.testing.assert_close(value, saved[key], msg=key)
    # ortho_init did run on the other streams: orthogonal rows have unit-ish norms.
    w = ext.vision_proj.weight.detach()
    torch.testing.assert_close(w @ w.T, 2.0 * torch.eye(w.shape[0]), atol=1e-4, rtol=1e-4)
    assert ext.loaded_from == {"backbone": str(weights)}
    # Protection is explicit: with keep_loaded_weights=False, apply reaches the backbone too.
    ext.keep_loaded_weights = False
    ext.apply(lambda m: torch.nn.init.zeros_(m.weight) if isinstance(m, torch.nn.Conv2d)
              else None)
    assert float(ext.backbone.conv1.weight.abs().sum()) == 0.0
