"""A preset's agents and the defaults it takes from them.

A preset (study file) names agents: registry agents, arms of a shipped study, or its own
``arms`` (:mod:`sb3_essgg.zoo.arms`: a base agent and the knobs each arm changes). Its ``set``
mapping changes knobs of every agent it runs, each keeping its name (``set: {rho: 0.006}``).
What a preset leaves out comes from its agents: each run's training steps (the agent's
``n_timesteps``), the visibility rule, the evaluation's step cap and action mode (those three
must then agree between the agents), and the image stream ``none``.
"""

from __future__ import annotations

from typing import Any

from sb3_essgg.zoo.agent import AgentSpec
from sb3_essgg.zoo.arms import ArmError, resolve_arms, with_knobs
from sb3_essgg.zoo.registry import agent_spec


class StudyError(ValueError):
    """A preset whose agents, arms or knobs do not resolve, or whose agents disagree on a
    default the preset leaves out."""


def preset_agents(preset: dict[str, Any], where: str) -> dict[str, AgentSpec]:
    """The :class:`AgentSpec` of every agent of ``preset`` (in its order), with the
    preset's ``set`` knobs applied; :class:`StudyError` naming ``where`` and the agent."""
    try:
        arms = resolve_arms(preset.get("arms"), where, agent_spec)
    except ArmError as err:
        raise StudyError(str(err)) from err
    knobs = preset.get("set") or {}
    out: dict[str, AgentSpec] = {}
    for name in preset.get("agents") or []:
        try:
            spec = arms[name] if name in arms else agent_spec(name)
        except ValueError as err:
            raise StudyError(f"{where}: agents: {err}") from err
        try:
            out[name] = with_knobs(spec, knobs, where) if knobs else spec
        except ArmError as err:
            raise StudyError(str(err)) from err
    return out


def _common(values: dict[str, Any], what: str, where: str, key: str) -> Any:
    """The one value every agent has for ``what``; StudyError asking for ``key`` if not."""
    if len({repr(v) for v in values.values()}) > 1:
        raise StudyError(f"{where}: the agents differ in {what} ({values}): give {key}")
    return next(iter(values.values()))


def with_agent_defaults(preset: dict[str, Any], agents: dict[str, AgentSpec], where: str
                        ) -> dict[str, Any]:
    """``preset`` with what it leaves out taken from ``agents``: ``vision`` (``none``),
    ``timesteps`` (a mapping agent → the agent's ``n_timesteps``), ``visibility_update``,
    ``eval.max_steps`` and ``eval.deterministic`` (each the value all agents share)."""
    out = {**preset, "vision": preset.get("vision", "none")}
    out["eval"] = ev = dict(preset.get("eval") or {})
    blocks = {name: spec.block(out["vision"]) for name, spec in agents.items()}
    env = {name: block.get("env_kwargs", {}) for name, block in blocks.items()}
    if "timesteps" not in preset:
        out["timesteps"] = {name: int(block["n_timesteps"]) for name, block in blocks.items()}
    if "visibility_update" not in preset:
        out["visibility_update"] = [_common(
            {n: e.get("visibility_update", "every_step") for n, e in env.items()},
            "the visibility rule", where, "visibility_update")]
    if "max_steps" not in ev:
        ev["max_steps"] = _common({n: int(e.get("max_steps", 40)) for n, e in env.items()},
                                  "the step cap", where, "eval.max_steps")
    if "deterministic" not in ev:
        ev["deterministic"] = _common({n: s.deterministic for n, s in agents.items()},
                                      "the evaluation's action mode", where,
                                      "eval.deterministic")
    return out
