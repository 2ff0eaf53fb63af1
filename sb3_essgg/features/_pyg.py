"""The PyG names this package uses, imported once.

``torch_geometric`` calls the deprecated ``torch.jit.script`` while it is imported, and torch
then prints a FutureWarning on every command; the warning is PyG's, not about our code, so it
is silenced for this import only.
"""

import warnings

with warnings.catch_warnings():
    warnings.filterwarnings("ignore", message=r".*torch\.jit\.script.*deprecated",
                            category=FutureWarning)
    from torch_geometric.nn import AttentionalAggregation, HGTConv
    from torch_geometric.utils import scatter, softmax

__all__ = ["AttentionalAggregation", "HGTConv", "scatter", "softmax"]
