"""Which soft visibility ``v`` (thesis eq. 13–14) a scene serves, and the exact conversion.

Eq. 13–14: ``v = 1 / (1 + exp(σ (d − c)))`` with ``c = c_base + k_size (s_max − s_ref)``, ``d``
the camera-to-object distance (m) and ``s_max`` the largest side of the object's box (m). The
thesis's environment computes v at run time with σ = 1.0, c_base = 3.5 m, k_size = 1.5,
s_ref = 0.5 m in every kitchen (6.3.1). The shipped recordings of FloorPlan13–15 hold exactly
that v; those of FloorPlan1–12 were made with σ = 1.5, c_base = 2.9 m (fit to 1e-14).

Since ``ln(1/v − 1) = σ (d − c)``, a recorded v converts to other parameters without the
distance: ``ln(1/v' − 1) = σ' (ln(1/v − 1) / σ + c − c')`` — for FloorPlan1–12 to the thesis's,
``v' = 1 / (1 + (1/v − 1)^(2/3) · e^(−0.6))``. :func:`scene_with_visibility` applies it to a
scene's whole visibility table; ``ESSGG-v0``'s ``visibility`` argument picks the parameters:

* ``"thesis"`` (default): σ 1.0, c_base 3.5, k_size 1.5, s_ref 0.5 in every kitchen;
* ``"recorded"``: the values as shipped (FloorPlan1–12 at σ 1.5, c_base 2.9), what every
  result of this project measured before the thesis visibility became the default;
* a mapping with ``sigma`` and ``c_base`` (and optionally ``k_size``, ``s_ref``).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from functools import lru_cache
from typing import Any

import numpy as np

from sb3_essgg.scenes.scene import Scene


@dataclass(frozen=True)
class VisibilityParams:
    """Eq. 13–14 parameters: steepness ``sigma`` (1/m), ``c_base`` (m), ``k_size``
    (dimensionless), ``s_ref`` (m)."""

    sigma: float
    c_base: float
    k_size: float = 1.5
    s_ref: float = 0.5

    def centre(self, s_max: np.ndarray) -> np.ndarray:
        """c = c_base + k_size (s_max − s_ref), metres, per object."""
        return self.c_base + self.k_size * (np.asarray(s_max, dtype=np.float64) - self.s_ref)


#: The thesis's parameters (6.3.1), also what the shipped FloorPlan13–15 recordings used.
THESIS = VisibilityParams(sigma=1.0, c_base=3.5)
#: What the shipped FloorPlan1–12 recordings (and their symmetric variants) used.
TRAIN_RECORDING = VisibilityParams(sigma=1.5, c_base=2.9)
#: The named settings of ``ESSGG-v0``'s ``visibility`` argument (``"recorded"``: as shipped).
VISIBILITY_NAMES = ("thesis", "recorded")
_KEYS = ("sigma", "c_base", "k_size", "s_ref")


def visibility_of(settings: Mapping[str, Any]) -> Any:
    """The ``visibility`` an env config, run record or saved ``env_kwargs`` was made with; one
    without the key predates the thesis default, so it had the recorded values."""
    return settings.get("visibility", "recorded")


def recorded_params(scene_name: str) -> VisibilityParams:
    """The parameters the shipped recording of ``scene_name`` used: FloorPlan1–12 (and their
    symmetric variants ``FloorPlanN@tag``) :data:`TRAIN_RECORDING`, any other scene (FloorPlan13–15,
    a kitchen built with ``build_thor``'s defaults) :data:`THESIS`."""
    base = scene_name.split("@", 1)[0]
    number = base.removeprefix("FloorPlan")
    if base != number and number.isdigit() and int(number) <= 12:
        return TRAIN_RECORDING
    return THESIS


def check_visibility(visibility: Any) -> str | dict[str, float]:
    """``visibility`` in its canonical form (a name of :data:`VISIBILITY_NAMES`, or a dict of
    the four parameters), or a ``ValueError`` naming what is wrong."""
    if isinstance(visibility, str):
        if visibility not in VISIBILITY_NAMES:
            raise ValueError(f"visibility={visibility!r}: expected one of {VISIBILITY_NAMES} "
                             f"or a mapping with 'sigma' and 'c_base' (eq. 13–14)")
        return visibility
    if not isinstance(visibility, Mapping):
        raise ValueError(f"visibility={visibility!r}: expected one of {VISIBILITY_NAMES} or a "
                         "mapping with 'sigma' and 'c_base' (eq. 13–14)")
    unknown = sorted(set(visibility) - set(_KEYS))
    missing = [k for k in ("sigma", "c_base") if k not in visibility]
    if unknown or missing:
        raise ValueError(f"visibility={dict(visibility)!r}: "
                         + (f"unknown keys {unknown}; " if unknown else "")
                         + (f"missing {missing}; " if missing else "")
                         + f"expected keys {list(_KEYS)} (k_size, s_ref optional)")
    out = asdict(THESIS)
    for key, value in visibility.items():
        if isinstance(value, bool) or not isinstance(value, numbers.Real) \
                or not math.isfinite(value):
            raise ValueError(f"visibility[{key!r}]={value!r}: expected a finite number")
        out[key] = float(value)
    if out["sigma"] <= 0:
        raise ValueError(f"visibility['sigma']={out['sigma']!r}: expected > 0 (1/m)")
    return out


def visibility_params(visibility: Any, scene_name: str) -> VisibilityParams:
    """The eq. 13–14 parameters ``visibility`` gives ``scene_name``'s v."""
    spec = check_visibility(visibility)
    if spec == "recorded":
        return recorded_params(scene_name)
    if spec == "thesis":
        return THESIS
    return VisibilityParams(**spec)


def convert_visibility(v: np.ndarray, s_max: np.ndarray, source: VisibilityParams,
                       target: VisibilityParams) -> np.ndarray:
    """v computed with ``source`` → the v of the same distance under ``target`` (float64).

    ``ln(1/v' − 1) = σ' (ln(1/v − 1) / σ + c − c')``; v = 1 stays 1. ``s_max`` (m) per entry
    matters only where the two parameter sets differ in ``k_size`` or ``s_ref``.
    """
    v = np.asarray(v, dtype=np.float64)
    with np.errstate(divide="ignore"):  # v = 1: log(0) = −inf, which maps to v' = 1
        logit = np.log(1.0 / v - 1.0)
    shift = source.centre(s_max) - target.centre(s_max)
    with np.errstate(over="ignore"):  # exp overflow → v' = 0 limit, clipped below
        out = 1.0 / (1.0 + np.exp(target.sigma * (logit / source.sigma + shift)))
    # The scene format keeps v in (0, 1]: an entry pushed below the smallest float stays visible
    # with the smallest positive v instead of vanishing from the table.
    return np.maximum(out, np.finfo(np.float64).tiny)


@lru_cache(maxsize=128)
def _converted(scene: Scene, target: VisibilityParams) -> Scene:
    source = recorded_params(scene.name)
    s_max = scene.aabb_size.max(axis=1)[scene.vis_objects]
    values = convert_visibility(scene.vis_values, s_max, source, target)
    return replace(scene, vis_values=values)


def scene_with_visibility(scene: Scene, visibility: Any = "thesis") -> Scene:
    """``scene`` serving the v of ``visibility`` (see the module docstring): the scene itself
    where its recording already used those parameters, else a converted copy (same name and
    source file, its own :attr:`~Scene.fingerprint`), cached per (scene, parameters)."""
    target = visibility_params(visibility, scene.name)
    if target == recorded_params(scene.name):
        return scene
    return _converted(scene, target)
