"""Node states and graph vectors remembered while acting, inside one acting scope.

While a rollout is collected no weight changes, so a graph node whose HGT-layer output was
computed at an earlier step needs no new computation: consecutive steps share most of the
global scene graph (a 40-step rollout of the training kitchens: 2,214 GSSG node-steps, 602 and
685 distinct states after the first and second layer). :class:`NodeStateMemo` keeps, per layer,
a table of the states met in the scope and the exact key of each, so acting computes only the
new ones — the same rows a fresh computation gives, to float rounding.

Keys are exact (bytes, not hashes), as in :mod:`.node_classes`: layer 0 keys a node by its type
and input features; layer ``l + 1`` by its own layer-``l`` row and the sorted list of
(edge type, source's layer-``l`` row) over its incoming edges — everything an HGT layer's
output depends on.

The memo serves only inside :func:`acting_memo`, a scope where the weights are fixed by
construction: one rollout collection (:class:`~sb3_essgg.common.sequence.SequenceOnPolicyAlgorithm`
enters it itself; SB3's algorithms through :class:`~sb3_essgg.callbacks.ActingMemoCallback`).
The scope starts and ends empty, also on exceptions; a scope given a ``guard`` (the callback's:
"SB3's ``collect_rollouts`` of this model is still running") ends as soon as the guard fails,
so an exception that escapes SB3's ``learn`` mid-rollout, past every callback, leaves no scope
open. Everywhere else (``predict``, evaluation, ``torch.func.functional_call``, writes through
``param.data``, user code) every call computes afresh. Inside a scope the memo is keyed on
the encoder's weights too (:func:`weight_versions`: each parameter's and buffer's storage and
autograd version counter), so an in-place edit (``with torch.no_grad(): p.add_(1)``, an
optimiser step, ``load_state_dict``) or a replaced tensor makes it start afresh at the next
forward; a write through ``param.data`` moves no version counter (it bypasses autograd's
checks the same way), so code that writes so inside a scope must call
:func:`close_acting_memo`. A forward with gradients or in training mode inside a scope computes
afresh and ends the scope for that encoder (a step that may train means the weights may change
next). Past :data:`MAX_ROWS` states or :data:`MAX_GRAPHS` graphs the memo starts afresh within
its scope.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numpy as np
import torch
from torch import Tensor, nn

#: A memo holding more whole-graph vectors than this starts afresh (≈ 40 MB at width 512).
MAX_GRAPHS = 20_000
#: Over all layers, a memo holding more states than this starts afresh: ≈ 200 MB with the
#: derived rows at width 256 (a 10-env × 40-step rollout holds ≈ 18,000).
MAX_ROWS = 50_000


def weight_versions(module: nn.Module) -> list[tuple[Tensor, int, int]]:
    """(tensor, storage address, version counter) of every parameter and buffer of
    ``module``: :func:`same_weights` between two calls unless a tensor was replaced or
    written in place (except through ``.data``, which has a version counter of its own)."""
    return [(t, t.data_ptr(), t._version) for t in (*module.parameters(), *module.buffers())]


def same_weights(a: list[tuple[Tensor, int, int]] | None,
                 b: list[tuple[Tensor, int, int]] | None) -> bool:
    """Whether two :func:`weight_versions` name the same tensors, storages and versions."""
    return (a is not None and b is not None and len(a) == len(b)
            and all(t is u and rest == other for (t, *rest), (u, *other) in zip(a, b, strict=True)))


def graph_keys(arrays: list[np.ndarray]) -> list[bytes]:
    """One exact key per graph of a padded batch: ``arrays`` are the encoder's six inputs as
    numpy arrays (B, ...); the key holds their trailing shapes and every graph's bytes
    (padding included: other padding is only a miss)."""
    head = repr([a.shape[1:] for a in arrays]).encode()
    return [head + b"".join(a[i].tobytes() for a in arrays) for i in range(arrays[0].shape[0])]


def _lookup(book: dict[bytes, int], keys: list[bytes]) -> tuple[np.ndarray, np.ndarray]:
    """Rows of ``keys`` in ``book``; unseen keys get the next rows, in order of first sight.

    Returns ``ids`` (N,) int64 and ``new`` (K,) int64, the index into ``keys`` of the first
    occurrence of each unseen key (its row is ``len(book)`` before the call + position)."""
    ids = np.empty(len(keys), dtype=np.int64)
    new = []
    for i, key in enumerate(keys):
        row = book.get(key)
        if row is None:
            row = book[key] = len(book)
            new.append(i)
        ids[i] = row
    return ids, np.asarray(new, dtype=np.int64)


def input_keys(types: np.ndarray, feats: np.ndarray) -> list[bytes]:
    """Layer-0 keys: types (V,) int, feats (V, F) float → V byte strings (equal ⇔ same type
    and bit-identical features)."""
    v = types.shape[0]
    rows = np.concatenate([types.astype(np.int64).view(np.uint8).reshape(v, 8),
                           np.ascontiguousarray(feats).view(np.uint8).reshape(v, -1)], 1)
    return np.ascontiguousarray(rows).view(np.dtype((np.void, rows.shape[1]))).ravel().tolist()


def neighbourhood_keys(ids: np.ndarray, src: np.ndarray, dst: np.ndarray,
                       edge_type: np.ndarray, n_types: int) -> list[bytes]:
    """Layer ``l + 1`` keys: each node's layer-``l`` row ``ids`` (V,) followed by its incoming
    (edge type, source row) pairs, sorted. src/dst/edge_type (L,) int64 (messages src → dst).
    The byte length fixes the in-degree, so equal keys mean equal multisets."""
    key = ids[src] * n_types + edge_type
    order = np.lexsort((key, dst))
    sorted_keys = key[order].astype(np.int64).tobytes()
    bounds = (np.searchsorted(dst[order], np.arange(ids.shape[0] + 1)) * 8).tolist()
    own = ids.astype(np.int64).tobytes()
    return [own[8 * i:8 * i + 8] + sorted_keys[bounds[i]:bounds[i + 1]]
            for i in range(ids.shape[0])]


class _Rows:
    """A growing (rows, width) table: amortised O(1) appends (capacity doubles). Emptied by
    ``n = 0``, it keeps its memory: writing fresh pages costs ≈ 0.6 ms per MB here (page
    faults), more than computing the rows."""

    def __init__(self) -> None:
        self.buffer: Tensor | None = None
        self.n = 0

    @property
    def data(self) -> Tensor:
        return self.buffer[:self.n]

    def append(self, rows: Tensor) -> None:
        need = self.n + rows.shape[0]
        if (self.buffer is None or need > self.buffer.shape[0]
                or (self.buffer.dtype, self.buffer.device) != (rows.dtype, rows.device)
                # an inference tensor cannot be written outside torch.inference_mode
                or self.buffer.is_inference() != torch.is_inference_mode_enabled()):
            bigger = rows.new_empty(max(2 * need, 64), rows.shape[1])
            if self.buffer is not None:
                bigger[:self.n] = self.data
            self.buffer = bigger
        self.buffer[self.n:need] = rows
        self.n = need


class NodeStateMemo:
    """Per-layer tables of node states and their keys for one graph encoder, and the vectors
    of whole graphs met before (``graphs``: a pose's LSSG is a fixed graph, and the GSSG often
    does not change for a step); in use only while :attr:`active` (see :func:`acting_memo`).

    ``states[l].data`` (rows, hidden) holds the layer-``l`` states met so far (layer 0: the
    input embedding) and ``books[l]`` maps each key to its row; :meth:`derived` keeps
    functions of those rows (an HGT layer's key/query/value projection, the edge projection's
    node part), computed once per row, and :meth:`constant` functions of the weights only.
    ``hits`` counts the graph vectors and node states taken from an earlier call instead of
    computed, since the memo was built (a diagnostic: scopes do not reset it, copies start
    at 0)."""

    def __init__(self) -> None:
        self._active = False
        self.owner: object | None = None
        self.guard: Callable[[], bool] | None = None
        self.hits = 0
        self.clear()

    @property
    def active(self) -> bool:
        """Whether the memo serves: opened and not closed, and its guard (if any) still
        holds (a failed guard closes it here)."""
        if self._active and self.guard is not None and not self.guard():
            self.close()
        return self._active

    def open(self, guard: Callable[[], bool] | None = None) -> object:
        """Start serving, empty (the weights must stay fixed until :meth:`close`), until
        :meth:`close` or until ``guard()`` is false; returns this opening's token for
        :meth:`close`."""
        self.clear()
        self._active, self.owner, self.guard = True, object(), guard
        return self.owner

    def close(self, owner: object | None = None) -> None:
        """Stop serving and forget everything; with ``owner`` (a token of :meth:`open`) only
        if that opening is still the current one: a stale scope (left open by an exception,
        finalised later by the garbage collector) must not close a newer scope's memo."""
        if owner is not None and owner is not self.owner:
            return
        self._active, self.owner, self.guard = False, None, None
        self.clear()

    def clear(self, n_layers: int = 0) -> None:
        """Forget every state (the tables keep their memory for the next ones)."""
        self.books: list[dict[bytes, int]] = [{} for _ in range(n_layers + 1)]
        old = getattr(self, "states", [])
        self.states = old if len(old) == n_layers + 1 else [_Rows() for _ in range(n_layers + 1)]
        self.derived_rows: dict[str, _Rows] = getattr(self, "derived_rows", {})
        for table in (*self.states, *self.derived_rows.values()):
            table.n = 0
        self.constants: dict[str, Tensor] = {}
        self.graphs: dict[bytes, Tensor] = {}  # whole-graph vectors (2·hidden,) by graph key
        self.weights: list | None = None  # weight_versions of what the tables hold

    def __getstate__(self) -> dict:  # copies and pickles start closed and empty
        return {}

    def __setstate__(self, state: dict) -> None:
        self.__init__()

    def prepare(self, n_layers: int, weights: list) -> None:
        """Start afresh past the size limits, for another number of layers or when the
        encoder's ``weights`` (:func:`weight_versions`) are not those the tables hold."""
        rows = sum(t.n for t in self.states)
        if (rows > MAX_ROWS or len(self.graphs) > MAX_GRAPHS or len(self.states) != n_layers + 1
                or not same_weights(weights, self.weights)):
            self.clear(n_layers)
            self.weights = weights

    def graph_vectors(self, keys: list[bytes]) -> list[Tensor | None]:
        """The remembered vector (2·hidden,) of each graph key, None where unseen."""
        vectors = [self.graphs.get(k) for k in keys]
        self.hits += sum(v is not None for v in vectors)
        return vectors

    def rows(self, layer: int, keys: list[bytes],
             compute: Callable[[np.ndarray], Tensor]) -> np.ndarray:
        """Rows of ``keys`` (N,) in layer ``layer``'s table, int64. ``compute(new)`` gives the
        states (K, hidden) of the unseen keys, ``new`` (K,) their indices into ``keys``."""
        seen = len(self.books[layer])
        ids, new = _lookup(self.books[layer], keys)
        self.hits += int((ids < seen).sum())
        if new.size:
            try:
                rows = compute(new)
            except BaseException:  # the book already names rows that were never written
                self.clear(len(self.states) - 1)
                raise
            self.states[layer].append(rows)
        return ids

    def derived(self, name: str, layer: int, fn: Callable[[Tensor], Tensor]) -> Tensor:
        """``fn(states[layer])`` (rows, ·) kept under ``name``; only rows added since the last
        call are computed (``fn`` must act row by row)."""
        table, out = self.states[layer], self.derived_rows.setdefault(name, _Rows())
        if out.n < table.n:
            out.append(fn(table.data[out.n:]))
        return out.data

    def constant(self, name: str, fn: Callable[[], Tensor]) -> Tensor:
        """``fn()``, a function of the weights only, computed once per weight version."""
        if name not in self.constants:
            self.constants[name] = fn()
        return self.constants[name]


def memos_of(module: nn.Module) -> list[NodeStateMemo]:
    """The memo of every graph encoder in ``module`` (an extractor, a policy, ...)."""
    return [m.memo for m in module.modules() if isinstance(getattr(m, "memo", None),
                                                           NodeStateMemo)]


@contextmanager
def acting_memo(module: nn.Module, guard: Callable[[], bool] | None = None
                ) -> Iterator[list[NodeStateMemo]]:
    """Scope in which the graph encoders of ``module`` serve from their memo (those built
    with ``reuse_states`` / ``reuse_graphs``): one rollout collection (a weight edit inside
    is detected, see the module's notes). The memos start empty and are emptied and turned
    off on exit, also on exceptions, or as soon as ``guard()`` is false (for a scope whose
    exit may be skipped). A memo already in a scope (nested use) is left to that scope.
    Yields the memos opened here."""
    opened = [(memo, memo.open(guard)) for memo in memos_of(module) if not memo.active]
    try:
        yield [memo for memo, _ in opened]
    finally:
        for memo, owner in opened:
            memo.close(owner)


def close_acting_memo(module: nn.Module) -> None:
    """Empty and turn off every memo of ``module``, whichever scope opened it (for a scope
    left open by an exception that escaped SB3's ``learn``, which calls no callback then)."""
    for memo in memos_of(module):
        memo.close()
