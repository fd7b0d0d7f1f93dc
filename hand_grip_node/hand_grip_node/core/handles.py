"""The handle of a request, resolved once: a preset name, a mapping of sizes, or the default.

Every layer (search, node, lookup, render) asks this module what a request's handle is, so
"" / "preset" / None mean the default preset everywhere, and a preset's sizes come from the
simulator's config (``config/handles.yaml``) only. No ROS in here.
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from .config import simulator_config


def simcore_handle(handle):
    """A request's handle as simcore takes it: a mapping of sizes as it is, a preset name, or
    None for the default preset, which callers also spell "" or "preset" (the CLI default)."""
    if isinstance(handle, Mapping):
        return handle
    return None if handle in (None, "", "preset") else str(handle)


def handle_geometry(handle, config=None) -> dict:
    """{width, height, depth, inclination (rad)} of a request's handle.

    A mapping is taken as it is (request convention: metres, radians); a preset name (or the
    default, see :func:`simcore_handle`) is looked up by the simcore config's
    ``handle_geometry`` (None: the default folder's config).
    """
    handle = simcore_handle(handle)
    if isinstance(handle, Mapping):
        return {"width": float(handle["width"]), "height": float(handle["height"]),
                "depth": float(handle["depth"]), "inclination": float(handle.get("inclination", 0.0))}
    config = config if config is not None else simulator_config()
    return dict(config.handle_geometry(handle))


def handle_presets(config=None) -> tuple[dict, str]:
    """(presets {name: {width, height, depth, inclination}}, default name) of a simcore config
    (None: the default folder's), in the geometry simcore simulates."""
    config = config if config is not None else simulator_config()
    presets = {str(name): handle_geometry(str(name), config) for name in config.handles["presets"]}
    return presets, str(config.handles["default"])


def grip_point(handle: Mapping[str, float], pull_up: bool) -> np.ndarray:
    """Centre of the handle's outer edge that the fingers wrap (wall frame).

    The handle is a cuboid on the wall at the origin (x across its width, y up its height,
    z out by its depth), rotated about x by ``inclination`` (positive: top face down and away
    from the wall). The outer top edge for a pull down, the outer bottom edge for a pull up.
    """
    y = -0.5 * handle["height"] if pull_up else 0.5 * handle["height"]
    z = handle["depth"]
    a = handle["inclination"]
    return np.array([0.0, y * math.cos(a) - z * math.sin(a), y * math.sin(a) + z * math.cos(a)])
