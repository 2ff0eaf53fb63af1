"""Graph encoder and ESSGGExtractor: batching, padding, empty graphs, SB3 round trip."""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import A2C
from stable_baselines3.common.preprocessing import preprocess_obs
from torch_geometric.nn import HGTConv

import sb3_essgg  # noqa: F401
from sb3_essgg.envs.observation import GRAPH_KEYS
from sb3_essgg.features import (
    ESSGGExtractor,
    FastHGTConv,
    GraphEncoder,
    graph_encoder,
    node_classes,
)
from sb3_essgg.features.node_classes import distinct_rows, refine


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


def _hgt_pair(meta: tuple, channels: int = 32, normal: bool = True
              ) -> tuple[HGTConv, FastHGTConv]:
    """HGTConv and FastHGTConv with the same weights: N(0, 1) everywhere (``normal``, so that
    the priors and skips are not their initial ones) or HGTConv's own initialisation."""
    torch.manual_seed(0)
    ref, fast = HGTConv(channels, channels, meta, heads=4), FastHGTConv(channels, channels,
                                                                         meta, heads=4)
    for p in ref.parameters() if normal else ():
        torch.nn.init.normal_(p)
    fast.load_state_dict(ref.state_dict())
    return ref, fast


def _grads(module: torch.nn.Module) -> dict[str, torch.Tensor]:
    return {n: p.grad.clone() for n, p in module.named_parameters() if p.grad is not None}


def _backward_weighted_sum(out: torch.Tensor) -> None:
    """Backpropagate a fixed weighted sum of ``out``, so every entry gets its own weight."""
    (out * torch.linspace(-1, 1, out.numel(), dtype=out.dtype).view_as(out)).sum().backward()


def _outputs_and_grads(conv: torch.nn.Module, x: torch.Tensor, edges: dict
                       ) -> dict[str, torch.Tensor]:
    """Output and every gradient (parameters, input) of a weighted sum of the output."""
    x = x.detach().clone().requires_grad_()
    conv.zero_grad(set_to_none=True)
    out = conv({"o": x}, edges)["o"]
    _backward_weighted_sum(out)
    return {"out": out.detach(), **_grads(conv), "x": x.grad}


def _scaled_error(got: torch.Tensor, want: torch.Tensor) -> float:
    got, want = got.detach().double(), want.detach().double()
    return float((got - want).abs().max() / want.abs().max())


@pytest.mark.parametrize("normal", [False, True])
def test_fast_hgt_equals_pyg_hgt_outputs_and_gradients(normal):
    """FastHGTConv sums in another order than HGTConv, so both are compared with HGTConv in
    float64: with HGTConv's initialisation the two float32 layers agree to 1e-5 (relative to
    each tensor's largest entry); with N(0, 1) weights (logits ~100, a near one-hot softmax)
    float32 itself is only good to ~3e-5, and no tensor of the fast layer may be further from
    the float64 result than 1.5 × HGTConv's worst float32 error (+1e-6)."""
    meta = (["o"], [("o", f"r{i}", "o") for i in range(5)])
    ref, fast = _hgt_pair(meta, normal=normal)
    x = torch.randn(30, 32)
    edges = {("o", f"r{i}", "o"): torch.randint(0, 30, (2, 25)) for i in (0, 3, 4)}
    want, got = _outputs_and_grads(ref, x, edges), _outputs_and_grads(fast, x, edges)
    exact = _outputs_and_grads(copy.deepcopy(ref).double(), x.double(), edges)
    assert want.keys() == got.keys() == exact.keys() and len(want) > 6
    # float32's own accuracy on this problem: HGTConv's worst error over all the tensors.
    rounding = max(_scaled_error(want[name], exact[name]) for name in want)
    tol = 1.5 * rounding + 1e-6 if normal else 1e-5
    for name in want:
        assert _scaled_error(got[name], exact[name] if normal else want[name]) <= tol, name
    # The single-node-type path (edge types as one tensor) is the same layer.
    ei = torch.cat(list(edges.values()), 1)
    single = fast.forward_single(x, ei, torch.tensor([0, 3, 4]).repeat_interleave(25))
    # (other row counts → other matmul blockings, and with N(0, 1) weights rounding grows:
    # the same tolerance as above, on the scale of the output)
    assert _scaled_error(single, got["out"]) <= tol
    # ... also from distinct input rows, outputs only for chosen nodes: node i's input is row
    # i % 10; edges run from rows to output nodes.
    types = torch.tensor([0, 3, 4]).repeat_interleave(25)
    rows = torch.arange(30) % 10
    plain = fast.forward_single(x[:10][rows], ei, types)
    every = fast.forward_single(x[:10], torch.stack([ei[0] % 10, ei[1]]), types, out_rows=rows)
    assert _scaled_error(every, plain) <= tol
    chosen = torch.tensor([3, 17, 29])
    into = (ei[1].unsqueeze(1) == chosen).nonzero()  # (edge, output position) pairs
    some = fast.forward_single(x[:10], torch.stack([ei[0, into[:, 0]] % 10, into[:, 1]]),
                               types[into[:, 0]], out_rows=rows[chosen])
    assert _scaled_error(some, plain[chosen]) <= tol
    other = {k: v.flip(0) for k, v in edges.items()}
    assert (fast({"o": x}, other)["o"] - got["out"]).abs().max() > 1e-3  # edges matter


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
        assert _scaled_error(got[t], want[t]) <= 1e-5, t


def test_fast_hgt_acting_path_equals_training_path_across_fused_adam_updates():
    meta = (["o"], [("o", f"r{i}", "o") for i in range(4)])
    _, fast = _hgt_pair(meta)
    x, ei = torch.randn(12, 32), torch.randint(0, 12, (2, 20))
    args = (x, ei, torch.tensor([1] * 12 + [2] * 8))
    with torch.no_grad():
        before = fast.forward_single(*args)
    torch.testing.assert_close(before, fast.forward_single(*args).detach())
    # Fused Adam updates in place without bumping tensor versions: nothing may be cached.
    opt = torch.optim.Adam(fast.parameters(), lr=0.1, fused=True)
    fast.forward_single(*args).square().sum().backward()
    opt.step()
    with torch.no_grad():
        after = fast.forward_single(*args)
    torch.testing.assert_close(after, fast.forward_single(*args).detach())
    assert (after - before).abs().max() > 1e-3


def test_fast_hgt_no_grad_matrices_follow_new_parameter_storage():
    """Without gradients the layer reads per-type views of its relation matrices, kept
    between calls; a parameter given new storage (``.data =``, as ``load_state_dict`` with
    ``assign=True`` or a device move does) must be read anew, in-place writes are seen."""
    meta = (["o"], [("o", f"r{i}", "o") for i in range(4)])
    ref, fast = _hgt_pair(meta)
    x, ei = torch.randn(12, 32), torch.randint(0, 12, (2, 20))
    args = (x, ei, torch.tensor([1] * 12 + [2] * 8))
    with torch.no_grad():
        first = fast.forward_single(*args)  # fills the views
        # a copy reads its own parameters, not the views of the original's
        twin = copy.deepcopy(fast)
        twin.k_rel.weight.zero_()
        assert (twin.forward_single(*args) - first).abs().max() > 1e-3
        torch.testing.assert_close(fast.forward_single(*args), first)
        for p in (fast.k_rel.weight, fast.v_rel.weight):
            p.data = p.data * 0.5 + 0.25  # new storage
        want = fast.forward_single(*args)
    torch.testing.assert_close(want, fast.forward_single(*args).detach())  # grad path
    with torch.no_grad():
        fast.v_rel.weight.mul_(-1.0)  # in place
        flipped = fast.forward_single(*args)
    torch.testing.assert_close(flipped, fast.forward_single(*args).detach())
    assert (flipped - want).abs().max() > 1e-3
    assert (want - ref({"o": x}, {("o", "r1", "o"): ei[:, :12],
                                  ("o", "r2", "o"): ei[:, 12:]})["o"]).abs().max() > 1e-3


def test_edge_vectors_equal_projection_of_the_concatenation():
    torch.manual_seed(0)
    enc = GraphEncoder(hidden=16, heads=2)
    x, rel = torch.randn(9, 16), torch.randint(0, enc.n_relations, (14,))
    edges = torch.randint(0, 9, (2, 14))
    want = enc.edge_proj(torch.cat([enc.relation_embedding(rel), x[edges[0]], x[edges[1]]], -1))
    got = enc._edge_vectors(enc._edge_node_part(x), enc._edge_relation_part(), edges, rel)
    torch.testing.assert_close(got, want, atol=1e-6, rtol=1e-5)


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


def test_gssg_only_extractor_is_the_full_extractors_gssg_part():
    env = gym.make("ESSGG-v0", scenes="FloorPlan1", observe_rgb=False)
    space = env.observation_space
    obs_list = [env.reset(seed=0)[0]] + [env.step((1, 1))[0] for _ in range(3)]
    batch = preprocess_obs({k: torch.as_tensor(np.stack([o[k] for o in obs_list]))
                            for k in obs_list[0]}, space)
    torch.manual_seed(0)
    full = ESSGGExtractor(space, vision="none", graph_hidden=32, graph_layers=1)
    gssg = ESSGGExtractor(space, vision="none", graph_hidden=32, graph_layers=1,
                          graphs=("gssg",))
    assert gssg.features_dim == 32 + 2 * 32 and not hasattr(gssg, "lssg")
    assert sum(p.numel() for p in gssg.parameters()) < sum(p.numel() for p in full.parameters())
    gssg.load_state_dict({k: v for k, v in full.state_dict().items()
                          if not k.startswith("lssg.")})
    with torch.no_grad():
        want, got = full(batch), gssg(batch)
        # the full output is [action, LSSG, GSSG]: the GSSG-only one drops the middle block
        torch.testing.assert_close(got, torch.cat([want[:, :32], want[:, 32 + 64:]], dim=1))
        blanked = {**batch, "lssg_node_mask": torch.zeros_like(batch["lssg_node_mask"])}
        torch.testing.assert_close(gssg(blanked), got)  # the LSSG is not read at all
    for bad in ((), ("gssg", "gssg"), ("map",)):
        with pytest.raises(ValueError, match="graphs="):
            ESSGGExtractor(space, vision="none", graphs=bad)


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


def _wl_reference(rows: list, src: list, dst: list, etype: list, rounds: int) -> list:
    """Node classes by exact Python signatures (own class, sorted incoming (type, class))."""
    col = [tuple(r) for r in rows]
    for _ in range(rounds):
        incoming = [[] for _ in col]
        for s, d, t in zip(src, dst, etype, strict=True):
            incoming[d].append((t, col[s]))
        col = [(c, tuple(sorted(inc))) for c, inc in zip(col, incoming, strict=True)]
    return col


def _same_partition(cls: torch.Tensor, signatures: list) -> bool:
    pairs = set(zip(cls.tolist(), signatures, strict=True))
    return len(pairs) == len(set(cls.tolist())) == len(set(signatures))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_node_classes_equal_exact_weisfeiler_lehman_classes(seed):
    """distinct_rows / refine give exactly the classes of the Python reference: a graph of
    repeated copies (many equal nodes) with a few extra edges (that split some)."""
    g = torch.Generator().manual_seed(seed)
    base = torch.randint(0, 3, (6, 2), generator=g)
    rows = base.repeat(5, 1)  # 30 nodes, 6 distinct rows
    src = torch.randint(0, 6, (12,), generator=g)
    dst = torch.randint(0, 6, (12,), generator=g)
    src = torch.cat([src + 6 * k for k in range(5)] + [torch.tensor([0, 7])])
    dst = torch.cat([dst + 6 * k for k in range(5)] + [torch.tensor([13, 25])])
    etype = torch.cat([torch.randint(0, 3, (12,), generator=g).repeat(5), torch.tensor([1, 2])])
    cls, rep = distinct_rows(rows)
    assert _same_partition(cls, _wl_reference(rows.tolist(), [], [], [], 0))
    assert torch.equal(cls[rep], torch.arange(rep.numel()))
    for rounds in (1, 2):
        cls_k, rep_k = cls, rep
        for _ in range(rounds):
            cls_k, rep_k = refine(cls_k, rep_k.numel(), src, dst, etype, 3)
        want = _wl_reference(rows.tolist(), src.tolist(), dst.tolist(), etype.tolist(), rounds)
        assert _same_partition(cls_k, want)
        assert rep_k.numel() < 30  # the copies collapse


def test_node_class_hash_collisions_fall_back_to_one_class_per_node(monkeypatch):
    """With a hash that collides always, nodes of equal rows and degree but different
    neighbours must not be merged: refine notices and returns one class per node."""
    monkeypatch.setattr(node_classes, "_PRIME", 1)  # every hash is 0
    cls = torch.tensor([0, 0, 1, 2])
    src, dst, etype = torch.tensor([2, 3]), torch.tensor([0, 1]), torch.tensor([0, 0])
    new, rep = refine(cls, 3, src, dst, etype, 1)
    assert torch.equal(new, torch.arange(4)) and torch.equal(rep, torch.arange(4))


def test_graph_encoder_dedupe_equals_plain_outputs_and_gradients(monkeypatch):
    """Encoding each class of equal nodes once (the default in batches) gives the plain
    per-node encoder's outputs and gradients to 1e-5, on consecutive steps that repeat most
    of the GSSG."""
    torch.manual_seed(0)
    _, obs = _observations()
    enc = GraphEncoder(hidden=64, heads=4)
    batch = _graph_batch(obs, "gssg")
    results = []
    for dedupe in (False, True):
        enc.dedupe = dedupe
        enc.zero_grad(set_to_none=True)
        out = enc(*batch)
        _backward_weighted_sum(out)
        results.append({"out": out.detach(), **_grads(enc)})
    plain, deduped = results
    assert plain.keys() == deduped.keys() and len(plain) > 10
    for name in plain:
        assert _scaled_error(deduped[name], plain[name]) <= 1e-5, name
    # Without gradients the classes are used from NO_GRAD_DEDUPE_MIN graphs on: same output.
    calls = []
    monkeypatch.setattr(graph_encoder, "refine", lambda *a: calls.append(1) or refine(*a))
    with torch.no_grad():
        enc.dedupe = True
        torch.testing.assert_close(enc(*batch), plain["out"], atol=1e-6, rtol=1e-5)
        assert not calls  # 8 graphs: the per-node path
        monkeypatch.setattr(graph_encoder, "NO_GRAD_DEDUPE_MIN", 2)
        torch.testing.assert_close(enc(*batch), plain["out"], atol=1e-6, rtol=1e-5)
        assert len(calls) == 2  # one refinement per layer
    # ... and the batch does repeat: far fewer distinct input rows than nodes.
    mask = batch[2].bool()
    rows = torch.cat([batch[0][mask].unsqueeze(1), batch[1][mask]], 1)
    assert distinct_rows(rows)[1].numel() < 0.6 * int(mask.sum())
