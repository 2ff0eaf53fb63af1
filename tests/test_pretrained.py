"""The pretrained agents shipped in the package load with their registry class and still score
their shipped guard evaluation: a change to the env's semantics shows here."""

from __future__ import annotations

import pytest

from sb3_essgg import pretrained
from sb3_essgg.zoo.registry import AGENTS


def test_shipped_agents_are_registry_agents_with_their_records():
    names = pretrained.available()
    assert "explorer_quick" in names
    total = 0
    for name in names:
        assert name in AGENTS
        rec = pretrained.record(name)
        assert rec["agent"] == name and rec["command"] and rec["guard_evaluation"] == \
            pretrained.GUARD
        assert 0.5 < rec["guard"]["node_recall"] <= 1 and 1 <= rec["guard"]["steps"] <= 200
        total += (pretrained.folder() / f"{name}.zip").stat().st_size
    assert total < 8e6  # a few MB in all


@pytest.mark.parametrize("name", pretrained.available())
def test_a_pretrained_agent_still_scores_its_shipped_figure(name):
    now = pretrained.check(name)
    assert now["node_recall"] == pytest.approx(pretrained.record(name)["guard"]["node_recall"],
                                               abs=pretrained.TOLERANCE["node_recall"])


def test_a_moved_score_or_an_unknown_name_is_reported(monkeypatch):
    name = pretrained.available()[0]
    shipped = pretrained.record(name)["guard"]
    monkeypatch.setattr(pretrained, "guard_score",
                        lambda n: {**shipped, "steps": shipped["steps"] + 1.0})
    with pytest.raises(AssertionError, match="steps.*the env.s semantics or the agent changed"):
        pretrained.check(name)
    with pytest.raises(ValueError, match="no pretrained agent 'nobody': shipped are"):
        pretrained.record("nobody")
