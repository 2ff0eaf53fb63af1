"""The preset format, as a table of fields, checked before anything runs.

:data:`PRESET_FIELDS` and :data:`EVAL_FIELDS` map each allowed key to a checker built from a
few value types (:func:`integer`, :func:`choice`, :func:`distinct_list`, …). A checker returns
the value (tuples as lists) or raises :class:`PresetError` saying which key, what it got and
what was expected; keys outside the table are refused with the allowed ones listed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from sb3_essgg.envs.graph_state import VISIBILITY_MODES
from sb3_essgg.experiments.study import StudyError, preset_agents, with_agent_defaults
from sb3_essgg.features.extractor import VISION_MODES
from sb3_essgg.scenes import SPLITS, SYMMETRIC_SPLITS
from sb3_essgg.scenes.visibility import VISIBILITY_NAMES

Check = Callable[[Any, str], Any]


class PresetError(ValueError):
    """A preset (or its command-line replacements) that does not fit the schema."""


@dataclass(frozen=True)
class Field:
    """One preset key: its checker, whether it must be given, and what it means."""

    check: Check
    required: bool = False
    help: str = ""


def _got(value: Any) -> str:
    kind = {bool: "a boolean", int: "an integer", float: "a float", str: "a string",
            list: "a list", dict: "a mapping"}.get(type(value), type(value).__name__)
    return f"{value!r} is {kind}"


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def integer(minimum: int) -> Check:
    """An int ≥ ``minimum`` (not a bool, not a float such as 1000.0, not a string)."""
    def check(value: Any, key: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            hint = ""
            if isinstance(value, float) and value.is_integer():
                hint = f" (write {int(value)})"
            elif isinstance(value, str) and _is_number(value):
                hint = " (YAML reads 1e3 as text: write the digits, e.g. 1000)"
            raise PresetError(f"{key}: {_got(value)}{hint}; expected an integer ≥ {minimum}")
        if value < minimum:
            raise PresetError(f"{key}: {value}; expected an integer ≥ {minimum}")
        return value
    return check


def choice(options: Sequence[str]) -> Check:
    """One of ``options``."""
    def check(value: Any, key: str) -> str:
        if value not in options:
            raise PresetError(f"{key}: {value!r}; expected one of {list(options)}")
        return value
    return check


def boolean(value: Any, key: str) -> bool:
    if not isinstance(value, bool):
        raise PresetError(f"{key}: {_got(value)}; expected true or false")
    return value


def text(value: Any, key: str) -> str:
    if not isinstance(value, str):
        raise PresetError(f"{key}: {_got(value)}; expected a string")
    return value


def mapping(value: Any, key: str) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise PresetError(f"{key}: {_got(value)}; expected a mapping")
    return value


def distinct_list(item: Check, what: str) -> Check:
    """A non-empty list of distinct ``item`` values (a YAML scalar is refused, not iterated)."""
    def check(value: Any, key: str) -> list[Any]:
        if not isinstance(value, list | tuple):
            raise PresetError(f"{key}: {_got(value)}; expected a list of {what}, e.g. "
                              f"[{value}]")
        if not value:
            raise PresetError(f"{key}: empty; expected at least one of {what}")
        items = [item(v, f"{key}[{i}]") for i, v in enumerate(value)]
        repeated = sorted({repr(v) for v in items if items.count(v) > 1})
        if repeated:
            raise PresetError(f"{key}: {', '.join(repeated)} given more than once; expected "
                              f"distinct {what} (each would be the same run, trained twice)")
        return items
    return check


def table(fields: dict[str, Field]) -> Check:
    """A mapping checked against ``fields`` (a nested table, e.g. ``eval``)."""
    def check(value: Any, key: str) -> dict[str, Any]:
        return validate_fields(mapping(value, key), fields, f"{key}.")
    return check


EVAL_FIELDS: dict[str, Field] = {
    "episodes": Field(integer(1), help="evaluation episodes per split"),
    "max_steps": Field(integer(1), help="step cap of evaluation episodes"),
    "splits": Field(distinct_list(choice(sorted([*SPLITS, *SYMMETRIC_SPLITS])), "split names"),
                    help="kitchen splits to evaluate on"),
    "deterministic": Field(boolean, help="greedy actions instead of sampling"),
    "train_window": Field(integer(1), help="training episodes averaged for the train table"),
    "scene_sampling": Field(choice(("cycle", "random"))),
    "plots": Field(integer(0), help="top-down PNGs of the first episodes"),
    "curve_episodes": Field(integer(0), help="> 0: evaluate every checkpoint"),
}

PRESET_FIELDS: dict[str, Field] = {
    "description": Field(text),
    "agents": Field(distinct_list(text, "agent names"), required=True,
                    help="registry agents, arms of a shipped study or of this preset"),
    "arms": Field(mapping, help="this study's own agents: {name: {base: AGENT, set: {...}}}"),
    "set": Field(mapping, help="knobs changed in every agent, each keeping its name"),
    "seeds": Field(distinct_list(integer(0), "integer seeds"), required=True),
    "timesteps": Field(integer(1), help="training env steps per run (default: the agent's)"),
    "episodes": Field(integer(1), help="training episodes per run (timesteps then caps it)"),
    "visibility_update": Field(distinct_list(choice(VISIBILITY_MODES), "visibility rules")),
    "visibility": Field(choice(VISIBILITY_NAMES),
                        help="eq. 13-14 parameters of v: thesis (default) or recorded"),
    "vision": Field(choice(VISION_MODES), help="the extractor's image stream (default none)"),
    "save_freq": Field(integer(1), help="checkpoint every this many steps"),
    "overrides": Field(mapping, help="nested dict merged into each agent's zoo block"),
    "eval": Field(table(EVAL_FIELDS)),
}


def validate_fields(values: dict[str, Any], fields: dict[str, Field], prefix: str = ""
                    ) -> dict[str, Any]:
    """``values`` checked against ``fields``: unknown and missing keys, then each value."""
    unknown = sorted(set(values) - set(fields))
    if unknown:
        raise PresetError(f"unknown keys {[prefix + k for k in unknown]}; allowed: "
                          f"{sorted(fields)}")
    missing = sorted(k for k, f in fields.items() if f.required and k not in values)
    if missing:
        raise PresetError(f"missing {[prefix + k for k in missing]}")
    return {k: fields[k].check(v, prefix + k) for k, v in values.items()}


def validate_preset(preset: Any, where: str) -> dict[str, Any]:
    """``preset`` checked against :data:`PRESET_FIELDS`; :class:`PresetError` starts with
    ``where`` (e.g. ``preset file 'x.yml'``)."""
    if not isinstance(preset, dict):
        raise PresetError(f"{where}: {_got(preset)}; expected a mapping of "
                          f"{sorted(PRESET_FIELDS)}")
    try:
        checked = validate_fields(preset, PRESET_FIELDS)
    except PresetError as err:
        raise PresetError(f"{where}: {err}") from err
    try:  # the agents resolve and agree on what the preset leaves to them
        with_agent_defaults(checked, preset_agents(checked, where), where)
    except StudyError as err:
        raise PresetError(str(err)) from err
    return checked
