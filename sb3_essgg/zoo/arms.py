"""The arms of a study: agents that exist for one experiment, named in its study file (preset)
by a base agent and the knobs they change.

A preset's ``arms`` mapping::

    arms:
      explorer_rho002: {base: explorer_thesis, set: {rho: 0.002}}
      graph_ppo_gssg_world: {base: graph_ppo_gssg_ego, set: {node_frame: world}}
      graph_a2c_lstm_small: {builder: graph_a2c, algo: recurrent_a2c, set: {sequence_model: lstm}}

Each arm is an :class:`~sb3_essgg.zoo.registry.AgentSpec`: the base's builder and knobs with
``set`` applied (``unset``: knobs dropped, so the builder's default applies), the base's
algorithm and action mode unless ``algo`` / ``deterministic`` say otherwise. ``base`` is a
registry agent or another arm of the same study (an arm may share a registry agent's name:
then its base is that agent, and the name keeps the study's archived runs and their settings
hashes); ``builder`` + ``algo`` start from a builder alone. A ρ sweep is one line an arm.

:func:`shipped_arms` collects the arms of every shipped study, so that evaluating, reporting
or training an archived arm by name works outside its study; an arm of one name must mean the
same agent in every study that defines it, and one that shares a registry name stays in its own
study.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import replace
from importlib import resources
from typing import Any

import yaml

from sb3_essgg.zoo.agent import BUILDERS, AgentSpec

#: The keys of one arm.
ARM_KEYS = ("base", "builder", "algo", "set", "unset", "deterministic", "summary")


class ArmError(ValueError):
    """A study's arm that cannot be built (unknown base, key or knob; a cycle of bases)."""


def _base_of(name: str, entry: dict[str, Any], where: str, arms: Mapping[str, Any],
             resolve: Callable[[str], AgentSpec], lookup: Callable[[str], AgentSpec]
             ) -> AgentSpec:
    if ("base" in entry) == ("builder" in entry):
        raise ArmError(f"{where}: arm {name!r} needs one of base (an agent) or builder + algo")
    if "builder" in entry:
        if entry["builder"] not in BUILDERS or "algo" not in entry:
            raise ArmError(f"{where}: arm {name!r}: builder {entry['builder']!r} with an algo "
                           f"expected, builders {sorted(BUILDERS)}")
        return AgentSpec(name, entry["algo"], "", entry["builder"])
    base = entry["base"]
    if base in arms and base != name:
        return resolve(base)
    try:
        return lookup(base)
    except ValueError as err:
        raise ArmError(f"{where}: arm {name!r}: base: {err}") from err


def _knobs(name: str, entry: dict[str, Any], base: AgentSpec, where: str) -> dict[str, Any]:
    changes, dropped = entry.get("set") or {}, entry.get("unset") or []
    if not isinstance(changes, dict) or not isinstance(dropped, list):
        raise ArmError(f"{where}: arm {name!r}: set must be a mapping of knobs and unset a "
                       f"list of knob names, got {changes!r} / {dropped!r}")
    missing = sorted(set(dropped) - set(base.knobs))
    if missing:
        raise ArmError(f"{where}: arm {name!r}: unset {missing}, knobs {base.name!r} does "
                       f"not set (it sets {sorted(base.knobs)})")
    return {**{k: v for k, v in base.knobs.items() if k not in dropped}, **changes}


def _built(spec: AgentSpec, problem: str) -> AgentSpec:
    """``spec`` once its block was built (a bad knob fails now): ArmError ``problem: …``."""
    try:
        spec.block("none")
    except ValueError as err:
        raise ArmError(f"{problem}: {err}") from err
    return spec


def with_knobs(spec: AgentSpec, knobs: Mapping[str, Any], where: str) -> AgentSpec:
    """``spec`` under its own name with ``knobs`` changed (a preset's ``set``), built once."""
    changed = replace(spec, knobs={**spec.knobs, **knobs})
    return _built(changed, f"{where}: set {dict(knobs)} on {spec.name!r}")


def resolve_arms(arms: Mapping[str, Any] | None, where: str,
                 lookup: Callable[[str], AgentSpec]) -> dict[str, AgentSpec]:
    """The :class:`AgentSpec` of every arm of a study's ``arms`` mapping, each built once
    (a bad knob fails here, naming the study and the arm).

    :param where: the study, for messages (e.g. ``preset 'graph_ablation'``).
    :param lookup: the agent a ``base`` names outside the study (ValueError if none).
    """
    arms = dict(arms or {})
    done: dict[str, AgentSpec] = {}
    stack: list[str] = []

    def resolve(name: str) -> AgentSpec:
        if name in done:
            return done[name]
        if name in stack:
            raise ArmError(f"{where}: arms {' → '.join([*stack, name])} are each other's base")
        entry = arms[name]
        if not isinstance(entry, dict) or set(entry) - set(ARM_KEYS):
            raise ArmError(f"{where}: arm {name!r}: {entry!r}; expected a mapping of "
                           f"{list(ARM_KEYS)}")
        stack.append(name)
        base = _base_of(name, entry, where, arms, resolve, lookup)
        stack.pop()
        changed = entry.get("set") or {}
        summary = entry.get("summary") or (f"{where}'s arm: {base.name} with {changed}"
                                           if base.name != name else f"{where}'s {name}")
        spec = AgentSpec(name, entry.get("algo", base.algo), summary, base.builder,
                         _knobs(name, entry, base, where),
                         bool(entry.get("deterministic", base.deterministic)), base.report)
        done[name] = _built(spec, f"{where}: arm {name!r} does not build")
        return spec

    return {name: resolve(name) for name in arms}


def shipped_studies() -> dict[str, dict[str, Any]]:
    """Every shipped study file (``sb3_essgg/experiments/presets/*.yml``) by name, as parsed
    YAML (unchecked: :mod:`sb3_essgg.experiments.schema` checks a preset when it is run)."""
    folder = resources.files("sb3_essgg") / "experiments" / "presets"
    return {p.name[:-4]: yaml.safe_load(p.read_text()) for p in sorted(
        folder.iterdir(), key=lambda p: p.name) if p.name.endswith(".yml")}


_SHIPPED: dict[int, dict[str, AgentSpec]] = {}


def shipped_arms(registry: Mapping[str, AgentSpec]) -> dict[str, AgentSpec]:
    """The arms of every shipped study, on ``registry``'s agents, except those that share a
    registry agent's name (computed once); ArmError if two studies define one name
    differently."""
    if id(registry) in _SHIPPED:
        return _SHIPPED[id(registry)]

    def lookup(name: str) -> AgentSpec:
        if name not in registry:
            raise ValueError(f"{name!r} is not a registry agent: expected one of "
                             f"{sorted(registry)}")
        return registry[name]

    found: dict[str, tuple[str, AgentSpec]] = {}
    for study, preset in shipped_studies().items():
        arms = (preset or {}).get("arms") or {}
        for name, spec in resolve_arms(arms, f"preset {study!r}", lookup).items():
            if name in registry:
                continue
            if name in found and _settings(found[name][1]) != _settings(spec):
                raise ArmError(f"arm {name!r} of preset {study!r} differs from the arm of the "
                               f"same name in preset {found[name][0]!r}")
            found.setdefault(name, (study, spec))
    _SHIPPED[id(registry)] = {name: spec for name, (_, spec) in found.items()}
    return _SHIPPED[id(registry)]


def _settings(spec: AgentSpec) -> tuple[Any, ...]:
    return spec.algo, spec.builder, repr(sorted(spec.knobs.items())), spec.deterministic
