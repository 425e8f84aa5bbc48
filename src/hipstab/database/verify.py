"""``hipstab db verify``: re-simulate a sample of a database's trajectories with this code.

The store's attributes say what built it (plugin and parameters, wall, settings and their
class, an injected trajectory function); a seeded random sample of done grid points is
simulated again from both start ingrowths, resampled onto the store's time grid exactly as
a build does, and compared with the stored ``h_b``, ``h_m``, ``t_end`` and ``status``. The
report gives the largest differences and where they occur, and whether the code
fingerprint still matches; a build is deterministic, so a store made by this code
differs by exactly 0.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

import cattrs
import numpy as np

from hipstab.database.build import build_database, default_simulate, time_grid_from_attrs
from hipstab.database.grid import StressGrid
from hipstab.database.identity import code_fingerprint
from hipstab.database.store import STATUS_NAMES, open_store, read_array, read_done, verify_done_data
from hipstab.support.errors import InputError


def _import(qualified: str, path: Path, field: str):
    module, _, name = qualified.rpartition(".")
    try:
        obj = importlib.import_module(module)
        for part in name.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError, ValueError) as exc:
        raise InputError(f"cannot import {qualified!r} ({exc})", file=str(path), field=field) from None
    return obj


def rebuild_inputs(path: Path, attributes: dict[str, Any]):
    """(model, wall, settings, simulate) that built the store, from its attributes."""
    from hipstab.support.errors import UnknownPluginError
    from hipstab.registry import get_registry

    conv = cattrs.Converter()
    try:
        cls = get_registry().local_model(attributes.get("plugin"))
    except UnknownPluginError as exc:
        raise InputError(exc.reason, file=str(path), field="plugin") from None
    try:
        model = conv.structure(attributes.get("parameters", {}), cls)
    except Exception as exc:
        raise InputError(f"cannot rebuild the model ({exc})", file=str(path),
                         field="parameters") from None
    settings_cls = _import(attributes.get("settings_type", "hipstab.local.LocalSettings"),
                           path, "settings_type")
    try:
        settings = conv.structure(attributes.get("settings", {}), settings_cls)
    except Exception as exc:
        raise InputError(f"cannot rebuild the settings ({exc})", file=str(path),
                         field="settings") from None
    named = attributes.get("simulate")
    simulate = _import(named, path, "simulate") if named else default_simulate()
    return model, attributes.get("wall", "roller"), settings, simulate


def integrity(root, path: Path) -> tuple[np.ndarray, list[str]]:
    """(usable done mask, corrupt chunks) of a store, every chunk decoded: a ``done`` chunk
    that does not decode, or a chunk marked done whose data are missing or do not decode,
    is named (such points are left out of the mask; ``hipstab db verify --repair`` or
    ``hipstab db build`` again recomputes them)."""
    done, problems = read_done(root, path)
    cy = root["done"].chunks[1]
    for i, j0 in verify_done_data(root, path, done):
        problems.append(f"chunk (row {i}, columns {j0}…) marked done but its data are missing "
                        "or corrupt")
        done[i, j0:j0 + cy] = False
    return done, problems


def repair_database(path: Path | str, workers: int = 0, progress: bool = False):
    """Recompute the corrupt or missing chunks of the store at ``path`` with the inputs its
    attributes name (the :func:`~hipstab.database.build.build_database` resume: chunks that
    are whole are kept); the build result."""
    path = Path(path)
    attributes = open_store(path).attrs.asdict()
    model, wall, settings, simulate = rebuild_inputs(path, attributes)
    g = attributes["grid"]
    grid = StressGrid(step=g["step_MPa"], sigma_min=g["sigma_min_MPa"], sigma_max=g["sigma_max_MPa"])
    return build_database(model, path, wall=wall, settings=settings, grid=grid,
                          times=time_grid_from_attrs(g), workers=workers, simulate=simulate,
                          progress=progress, chunk_y=int(open_store(path)["done"].chunks[1]))


def verify_database(path: Path | str, samples: int = 8, seed: int = 0) -> dict[str, Any]:
    """Decode every chunk (``problems``: the corrupt ones, see :func:`integrity`), then
    re-simulate ``samples`` of the sound done grid points (both starts); JSON-able report."""
    path = Path(path)
    root = open_store(path)
    attributes = root.attrs.asdict()
    model, wall, settings, simulate = rebuild_inputs(path, attributes)
    times = time_grid_from_attrs(attributes["grid"])
    done, problems = integrity(root, path)
    points = np.argwhere(done)
    if points.size == 0:
        raise InputError("no computed grid point to verify", file=str(path), field="done")
    rng = np.random.default_rng(seed)
    pick = points[np.sort(rng.choice(len(points), size=min(samples, len(points)), replace=False))]
    sx_all = read_array(root, "sigma_x", path)
    sy_all = read_array(root, "sigma_y", path)
    h_init = read_array(root, "h_init", path)
    t_grid = read_array(root, "t", path)
    worst = {"h_b": (0.0, None), "h_m": (0.0, None), "t_end": (0.0, None)}
    mismatched = []
    for i, j in pick:
        i, j = int(i), int(j)
        stored = {name: read_array(root, name, path, (i, j)) for name in
                  ("h_b", "h_m", "t_end", "status")}
        for k, h0 in enumerate(h_init):
            res = simulate(model, float(sx_all[i]), float(sy_all[j]), float(h0), wall, settings,
                           micromotion_mm=0.0, t_end=times.t_max)
            t = np.asarray(res.t, float)
            new = {"h_b": np.interp(t_grid, t, np.asarray(res.h_b, float)),
                   "h_m": np.interp(t_grid, t, np.asarray(res.h_m, float)),
                   "t_end": float(t[-1])}
            where = {"sigma_x": float(sx_all[i]), "sigma_y": float(sy_all[j]),
                     "h_init": float(h0)}
            for name, value in new.items():
                d = float(np.max(np.abs(np.asarray(value) - stored[name][k])))
                if not np.isfinite(d) or d > worst[name][0] or worst[name][1] is None:
                    worst[name] = (d if np.isfinite(d) else float("inf"), where)
            code = int(stored["status"][k])
            if STATUS_NAMES.get(code) != res.status:
                mismatched.append({**where, "stored": STATUS_NAMES.get(code, str(code)),
                                   "now": res.status})
    stored_fp = attributes.get("code_fingerprint")
    current_fp = code_fingerprint(model, None if simulate is default_simulate() else simulate)
    return {
        "path": str(path), "points": int(len(pick)), "trajectories": int(len(pick) * h_init.size),
        "max_abs_diff": {name: value for name, (value, _) in worst.items()},
        "where": {name: at for name, (_, at) in worst.items()},
        "status_mismatches": mismatched,
        "code_fingerprint": {"stored": stored_fp, "current": current_fp,
                             "same": stored_fp == current_fp},
        "problems": problems,
    }
