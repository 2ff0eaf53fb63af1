"""Sequence cores of the navigation policy (thesis 6.2.2): LSTM, causal Transformer, or none.

Every core maps per-step features laid out time-major, ``x`` (T, B, F), with ``episode_starts``
(T, B) (1 where an observation is the first of its episode) and a memory ``state`` to outputs
(T, B, out_dim) and the state after the last step. Rollouts call it with T = 1 (one step per
env); training replays a whole rollout with T = n_steps from the state stored at its start, so
acting and training run the same code. A state is a tuple of tensors whose dim 1 is the batch
(as in sb3-contrib's LSTM states), so it can be sliced, stored and converted uniformly:

* LSTM: ``(h, c)``, each (n_layers, B, hidden);
* Transformer: ``(k, v, t)`` with ``k``/``v`` (n_layers, B, window, d_model), a ring buffer of
  each layer's keys/values of the last ``window`` steps (step s in slot s % window), and ``t``
  (1, B) long, the number of steps of the current episode seen so far;
* none: ``()``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager

import torch
import torch.nn.functional as F
from torch import nn

SeqState = tuple[torch.Tensor, ...]
SEQUENCE_MODELS = ("lstm", "transformer", "none")


def select_state(state: SeqState, index: torch.Tensor | slice | int) -> SeqState:
    """The batch entries ``index`` of every state tensor (batch is dim 1)."""
    if isinstance(index, int):
        index = slice(index, index + 1)
    return tuple(s[:, index].contiguous() for s in state)


def clone_state(state: SeqState) -> SeqState:
    return tuple(s.detach().clone() for s in state)


@contextmanager
def _mkldnn(enabled: bool) -> Iterator[None]:
    """Switch oneDNN kernels on/off (only that flag) inside the block."""
    before = torch.backends.mkldnn.enabled
    torch.backends.mkldnn.enabled = enabled
    try:
        yield
    finally:
        torch.backends.mkldnn.enabled = before


class SequenceCore(nn.Module):
    """Base class: ``out_dim`` and zero ``initial_state``; subclasses implement ``forward``."""

    out_dim: int

    def initial_state(self, batch: int, device: torch.device | str = "cpu") -> SeqState:
        return ()

    def forward(self, x: torch.Tensor, episode_starts: torch.Tensor, state: SeqState,
                return_state: bool = True) -> tuple[torch.Tensor, SeqState]:
        raise NotImplementedError


class IdentityCore(SequenceCore):
    """``sequence_model="none"``: the feed-forward variant, no memory."""

    def __init__(self, in_dim: int) -> None:
        super().__init__()
        self.out_dim = in_dim

    def forward(self, x: torch.Tensor, episode_starts: torch.Tensor, state: SeqState,
                return_state: bool = True) -> tuple[torch.Tensor, SeqState]:
        return x, ()


class LSTMCore(SequenceCore):
    """Multi-layer LSTM whose state is zeroed where an episode starts, also inside a replayed
    batch (the thesis code replayed from the end-of-episode state instead).

    A replay of T > 1 steps runs every episode segment (an env's steps from one start to the
    next) as its own sequence of one packed ``nn.LSTM`` call: a segment that begins inside the
    batch starts from zeros, the first of each env from the given state. Sequential steps
    are then the longest segment, not T, and there is one call instead of one per boundary.

    :param in_dim: width of the per-step features.
    :param hidden: hidden size (thesis: 512).
    :param n_layers: stacked layers (thesis: 2).
    """

    def __init__(self, in_dim: int, hidden: int = 512, n_layers: int = 2) -> None:
        super().__init__()
        self.lstm = nn.LSTM(in_dim, hidden, num_layers=n_layers)
        self.out_dim = hidden

    def initial_state(self, batch: int, device: torch.device | str = "cpu") -> SeqState:
        shape = (self.lstm.num_layers, batch, self.lstm.hidden_size)
        return torch.zeros(shape, device=device), torch.zeros(shape, device=device)

    def forward(self, x: torch.Tensor, episode_starts: torch.Tensor, state: SeqState,
                return_state: bool = True) -> tuple[torch.Tensor, SeqState]:
        h, c = state
        starts = episode_starts.to(x.dtype)
        if x.shape[0] == 1:
            return self._step(x[0], starts[0], h, c)
        n_steps, batch = starts.shape
        # Segments in env-major order: flat index b·T + t of each segment's first step.
        new = starts.t().bool()
        new[:, 0] = True  # every env's first step opens a segment (its memory or zeros)
        first = torch.nonzero(new.reshape(-1)).flatten()
        lengths = torch.diff(first, append=first.new_tensor([batch * n_steps]))
        seg_env, seg_t0 = first // n_steps, first % n_steps
        seg_of = torch.cumsum(new.reshape(-1).long(), 0) - 1  # (B·T,) segment of each step
        # initial memory: the given one (zeroed where the first step starts an episode) for
        # an env's first segment, zeros for a segment that starts inside the batch
        keep = ((1.0 - starts[0]).index_select(0, seg_env) * (seg_t0 == 0)).view(1, -1, 1)
        h0, c0 = h.index_select(1, seg_env) * keep, c.index_select(1, seg_env) * keep
        # (longest, segments) grid of time-major input rows; rows past a segment's end are
        # any valid row (packing never reads them)
        longest, n_seg = int(lengths.max()), first.numel()
        t = (seg_t0 + torch.arange(longest, device=x.device).view(-1, 1)).clamp(max=n_steps - 1)
        rows = (t * batch + seg_env).reshape(-1)
        padded = x.reshape(n_steps * batch, -1).index_select(0, rows).view(longest, n_seg, -1)
        packed = nn.utils.rnn.pack_padded_sequence(padded, lengths.cpu(), enforce_sorted=False)
        # oneDNN's LSTM re-lays out its weights on every call and does not take packed
        # sequences: native kernel.
        with _mkldnn(False):
            out, (h, c) = self.lstm(packed, (h0.contiguous(), c0.contiguous()))
        out = nn.utils.rnn.pad_packed_sequence(out, total_length=longest)[0]
        # back to (T, B): step t of env b is row t − t0 of its segment
        seg = seg_of.view(batch, n_steps).t().reshape(-1)  # time-major
        step = torch.arange(n_steps, device=x.device).repeat_interleave(batch)
        out = out.reshape(longest * n_seg, -1).index_select(
            0, (step - seg_t0.index_select(0, seg)) * n_seg + seg)
        last = seg_of.view(batch, n_steps)[:, -1]  # each env's last segment holds its state
        return out.view(n_steps, batch, -1), (h.index_select(1, last), c.index_select(1, last))

    def _step(self, x: torch.Tensor, starts: torch.Tensor, h: torch.Tensor, c: torch.Tensor
              ) -> tuple[torch.Tensor, SeqState]:
        """One time step (acting): x (B, in_dim), starts (B,), h/c (n_layers, B, hidden) →
        ((1, B, hidden), (h, c)). ``nn.LSTM``'s own cell kernel layer by layer: the same
        arithmetic without its sequence machinery, which costs more than the cell at T = 1."""
        keep = (1.0 - starts).view(-1, 1)
        hs, cs = [], []
        for layer in range(self.lstm.num_layers):
            weights = [getattr(self.lstm, f"{name}_l{layer}") for name in
                       ("weight_ih", "weight_hh", "bias_ih", "bias_hh")]
            x, c_new = torch.lstm_cell(x, (h[layer] * keep, c[layer] * keep), *weights)
            hs.append(x)
            cs.append(c_new)
        return x.unsqueeze(0), (torch.stack(hs), torch.stack(cs))


def sinusoidal_encoding(pos: torch.Tensor, dim: int) -> torch.Tensor:
    """Sinusoidal encoding of integer step indices: (...,) → (..., dim) (sin ‖ cos halves)."""
    inv_freq = torch.exp(torch.arange(0, dim, 2, device=pos.device, dtype=torch.float32)
                         * (-math.log(10000.0) / dim))
    angles = pos.to(torch.float32).unsqueeze(-1) * inv_freq
    return torch.cat([torch.sin(angles), torch.cos(angles)], dim=-1)[..., :dim]


class CachedEncoderLayer(nn.TransformerEncoderLayer):
    """``nn.TransformerEncoderLayer`` (post-norm, ReLU, batch-first) with an explicit-key
    attention so the same code runs incrementally over a key/value cache or over a sequence.

    Without a cache and with a causal mask, :meth:`attend` equals the parent's ``forward``
    (tested). Queries and keys carry a step index ``pos`` and a segment id ``seg`` (same
    episode ⇔ same id); a query sees a key iff same segment, ``0 ≤ key pos ≤ query pos`` and
    ``key pos > query pos − window``.
    """

    def __init__(self, d_model: int, n_heads: int, ff_dim: int, dropout: float) -> None:
        super().__init__(d_model, n_heads, ff_dim, dropout, batch_first=True)

    def attend(self, x: torch.Tensor, qpos: torch.Tensor, qseg: torch.Tensor,
               past_k: torch.Tensor, past_v: torch.Tensor, past_pos: torch.Tensor,
               past_seg: torch.Tensor, window: int
               ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """x (B, L, D), qpos/qseg (B, L); past_k/past_v (B, P, D), past_pos/past_seg (B, P).

        Returns (layer output (B, L, D), this step's keys (B, L, D), values (B, L, D)).
        """
        b, n, d = x.shape
        heads = self.self_attn.num_heads
        q, k, v = F.linear(x, self.self_attn.in_proj_weight, self.self_attn.in_proj_bias
                           ).chunk(3, dim=-1)
        keys, vals = torch.cat([past_k, k], 1), torch.cat([past_v, v], 1)
        kpos = torch.cat([past_pos, qpos], 1).unsqueeze(1)  # (B, 1, P+L)
        kseg = torch.cat([past_seg, qseg], 1).unsqueeze(1)
        qp = qpos.unsqueeze(2)  # (B, L, 1)
        allowed = ((kseg == qseg.unsqueeze(2)) & (kpos >= 0) & (kpos <= qp)
                   & (kpos > qp - window))

        def split(t: torch.Tensor) -> torch.Tensor:  # (B, S, D) → (B, heads, S, D / heads)
            return t.view(b, t.shape[1], heads, d // heads).transpose(1, 2)

        p = self.self_attn.dropout if self.training else 0.0
        att = F.scaled_dot_product_attention(split(q), split(keys), split(vals),
                                             attn_mask=allowed.unsqueeze(1), dropout_p=p)
        att = self.self_attn.out_proj(att.transpose(1, 2).reshape(b, n, d))
        x = self.norm1(x + self.dropout1(att))
        ff = self.linear2(self.dropout(self.activation(self.linear1(x))))
        return self.norm2(x + self.dropout2(ff)), k, v


class TransformerCore(SequenceCore):
    """Causal Transformer encoder over the episode so far (thesis: 2 layers, d_model 512,
    4 heads, feed-forward 512, dropout 0.1), after a linear projection of the features and a
    sinusoidal encoding of the step index within the episode.

    Step t attends to steps max(0, t − window + 1) … t of its own episode only (the thesis code
    had no causal mask). Acting is incremental: each layer's keys/values of past steps are
    cached (ring buffer of ``window`` slots), so a step costs O(window), not a re-encoding.

    :param in_dim: width of the per-step features (projected to ``d_model``).
    :param d_model: model width (thesis: 512).
    :param n_layers: encoder layers (thesis: 2).
    :param n_heads: attention heads (thesis: 4); must divide ``d_model``.
    :param ff_dim: feed-forward width (thesis: 512).
    :param dropout: dropout of attention and feed-forward (thesis: 0.1).
    :param window: steps a step attends to, itself included (thesis: 40 = ``max_steps``).
    """

    def __init__(self, in_dim: int, d_model: int = 512, n_layers: int = 2, n_heads: int = 4,
                 ff_dim: int = 512, dropout: float = 0.1, window: int = 40) -> None:
        super().__init__()
        if window < 1:
            raise ValueError(f"context_window={window!r}: expected ≥ 1")
        if d_model % n_heads:
            raise ValueError(f"d_model={d_model} is not divisible by n_heads={n_heads}")
        self.proj = nn.Linear(in_dim, d_model)
        self.layers = nn.ModuleList(CachedEncoderLayer(d_model, n_heads, ff_dim, dropout)
                                    for _ in range(n_layers))
        self.d_model, self.window, self.out_dim = d_model, int(window), d_model

    def initial_state(self, batch: int, device: torch.device | str = "cpu") -> SeqState:
        kv = (len(self.layers), batch, self.window, self.d_model)
        return (torch.zeros(kv, device=device), torch.zeros(kv, device=device),
                torch.zeros((1, batch), dtype=torch.long, device=device))

    def forward(self, x: torch.Tensor, episode_starts: torch.Tensor, state: SeqState,
                return_state: bool = True) -> tuple[torch.Tensor, SeqState]:
        k_cache, v_cache, t = state
        n_steps, batch = x.shape[:2]
        w, dev = self.window, x.device
        # Step index and segment of every input: a start resets the index to 0 and opens a new
        # segment; inputs before the chunk's first start continue the cached episode (seg −1).
        idx = torch.arange(n_steps, device=dev).unsqueeze(1).expand(n_steps, batch)
        last_start = torch.where(episode_starts.bool(), idx, -1).cummax(dim=0).values
        pos = torch.where(last_start >= 0, idx - last_start, t[0].unsqueeze(0) + idx).T
        seg = last_start.T  # (B, T)
        # Step held by each cache slot j: the latest s < t with s ≡ j (mod w); < 0 = empty.
        j = torch.arange(w, device=dev).unsqueeze(0)
        t0 = t[0].unsqueeze(1)
        past_pos = t0 - 1 - torch.remainder(t0 - 1 - j, w)
        past_seg = torch.full_like(past_pos, -1)
        h = self.proj(x.transpose(0, 1)) + sinusoidal_encoding(pos, self.d_model)
        new_k, new_v = [], []
        for i, layer in enumerate(self.layers):
            h, k, v = layer.attend(h, pos, seg, k_cache[i], v_cache[i], past_pos, past_seg, w)
            new_k.append(k)
            new_v.append(v)
        out = h.transpose(0, 1)
        if not return_state:
            return out, state
        k_cache, v_cache = k_cache.clone(), v_cache.clone()
        rows = torch.arange(batch, device=dev)
        for s in range(max(0, n_steps - w), n_steps):  # later steps overwrite earlier slots
            slot = pos[:, s] % w
            for i in range(len(self.layers)):
                k_cache[i, rows, slot] = new_k[i][:, s].detach()
                v_cache[i, rows, slot] = new_v[i][:, s].detach()
        return out, (k_cache, v_cache, (pos[:, -1] + 1).unsqueeze(0))


def make_core(sequence_model: str, in_dim: int, hidden_dim: int = 512, n_layers: int = 2,
              n_heads: int = 4, ff_dim: int = 512, dropout: float = 0.1,
              context_window: int = 40) -> SequenceCore:
    """The core named ``sequence_model`` (``"lstm"``, ``"transformer"`` or ``"none"``)."""
    if sequence_model == "lstm":
        return LSTMCore(in_dim, hidden_dim, n_layers)
    if sequence_model == "transformer":
        return TransformerCore(in_dim, hidden_dim, n_layers, n_heads, ff_dim, dropout,
                               context_window)
    if sequence_model == "none":
        return IdentityCore(in_dim)
    raise ValueError(f"sequence_model={sequence_model!r}: expected one of {SEQUENCE_MODELS}")
