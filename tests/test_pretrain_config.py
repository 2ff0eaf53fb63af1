"""PretrainConfig: the CLI builds it from its flags, and its recorded form (what --resume
compares) keeps the keys that state.pt files written before the config object have."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from sb3_essgg.imitation.pretrain import (
    GRAD_CLIP,
    RESUMABLE_CHANGES,
    PretrainConfig,
    config_from_argv,
)

#: The ``config`` keys of metrics.json / state.pt as written by earlier versions.
RECORDED_KEYS = ["demo_files", "demo_sha256", "vision", "epochs", "patience", "batch_size", "lr",
                 "seed", "val_fraction", "extractor_kwargs", "lstm_hidden", "lstm_layers",
                 "head_hidden", "grad_clip", "device", "progress"]


def test_cli_defaults_are_the_config_defaults():
    assert config_from_argv([]) == PretrainConfig(demos=Path("data/demos"),
                                                  out=Path("logs/pretrain"))


def test_cli_flags_map_to_fields():
    cfg = config_from_argv(["--demos", "d", "--out=o", "--vision", "cached", "--epochs", "3",
                            "--patience", "2", "--batch-size", "4", "--lr", "0.5", "--seed", "7",
                            "--resume", "--graph-hidden", "16", "--graph-heads", "2",
                            "--graph-layers", "1", "--lstm-hidden", "8", "--lstm-layers", "1",
                            "--head-hidden", "9", "--val-fraction", "0.3", "--vision-weights",
                            "w.pt", "--cache-dir", "c", "--device", "cpu", "--no-progress"])
    assert cfg == PretrainConfig(Path("d"), Path("o"), "cached", 3, 2, 4, 0.5, 7, True, 16, 2, 1,
                                 8, 1, 9, 0.3, "w.pt", "c", "cpu", False)


@pytest.mark.parametrize("argv", [["--epochs", "0"], ["--patience", "0"], ["--batch-size", "0"],
                                  ["--val-fraction", "1"], ["--vision", "bogus"]])
def test_cli_rejects_bad_values(argv):
    with pytest.raises(SystemExit):
        config_from_argv(argv)


def test_config_rejects_unknown_vision_and_is_frozen():
    with pytest.raises(ValueError, match="vision='bogus'"):
        PretrainConfig(vision="bogus")
    with pytest.raises(dataclasses.FrozenInstanceError):
        PretrainConfig().lr = 1.0  # type: ignore[misc]


def test_recorded_form_keeps_the_checkpoint_keys():
    cfg = PretrainConfig(vision="frozen", vision_weights="w.pt", graph_hidden=16, lr=0.01)
    rec = cfg.recorded(["a.npz", "b.npz"], ["0" * 64, "1" * 64])
    assert list(rec) == RECORDED_KEYS
    assert set(RESUMABLE_CHANGES) <= set(rec)
    assert rec["demo_files"] == ["a.npz", "b.npz"] and rec["lr"] == 0.01
    assert rec["demo_sha256"] == ["0" * 64, "1" * 64]
    assert rec["grad_clip"] == GRAD_CLIP
    assert rec["extractor_kwargs"] == {"vision": "frozen", "graph_hidden": 16, "graph_heads": 4,
                                       "graph_layers": 2, "vision_weights": "w.pt"}
    # Weights only matter where the extractor runs the ResNet itself.
    assert "vision_weights" not in PretrainConfig(vision="cached",
                                                  vision_weights="w.pt").extractor_kwargs
