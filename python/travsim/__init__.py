"""travsim from Python: terrains, trials, campaigns, models, maps and paths, as numpy arrays.

Every function calls the same C++ library as the `travsim` command line, so the numbers agree with
the CLI's on the same inputs. Bad input raises ValueError (travsim.InputError) with the library's
message; a failed simulation raises travsim.SimulationError (a RuntimeError); `plan_or_raise` raises
NoPathError. Units are SI (m, rad, s) as the names say.
"""
from __future__ import annotations

from dataclasses import dataclass

from ._travsim import (  # noqa: F401  (the public API)
    InputError,
    Model,
    SimulationError,
    Terrain,
    campaign,
    envelope,
    features as _features,
    generate_terrain,
    geometric_labels,
    load_maps,
    load_model,
    load_terrain,
    maps,
    patches,
    plan,
    render_scene,
    replay,
    robot,
    robots,
    save_terrain,
    settle,
    terrain_from_heights,
    train,
    trial,
)

DIRECTIONS = ("N", "NE", "E", "SE", "S", "SW", "W", "NW")  # the maps' band order


class NoPathError(RuntimeError):
    """No path joins start and goal on the maps (the CLI's exit code 3)."""


@dataclass(frozen=True)
class Georeference:
    """Where a terrain's grid lies: x = gt[0] + col * gt[1], y = gt[3] + row * gt[5] (GDAL's order)."""

    crs_wkt: str
    geotransform: tuple
    resolution_m: float


def georeference(terrain: Terrain) -> Georeference:
    return Georeference(terrain.crs_wkt, tuple(terrain.geotransform), terrain.resolution_m)


def features(terrain: Terrain, tile_m: float = 0.65, robot: str | None = None, as_dataframe: bool | None = None):
    """features.csv's columns for every tile x 8 directions: a dict of numpy arrays, or a pandas
    DataFrame when pandas is installed (as_dataframe=None) or asked for (True)."""
    columns = _features(terrain, tile_m, robot)
    if as_dataframe is False:
        return columns
    try:
        import pandas  # optional
    except ImportError:
        if as_dataframe:
            raise
        return columns
    return pandas.DataFrame(columns)


def plan_or_raise(maps_array, start_m, goal_m, **kwargs) -> dict:
    """plan(), raising NoPathError (with the planner's reason) instead of returning found=False."""
    result = plan(maps_array, start_m, goal_m, **kwargs)
    if not result["found"]:
        raise NoPathError(result["why_not"] or "no path")
    return result


def load_patches(out_dir):
    """The patches `patches()` (or `travsim patches`) wrote: (float32 N x rows x cols array, labels as a
    dict of lists from labels.csv, one entry per patch in the same order)."""
    import csv
    import os

    import numpy

    with open(os.path.join(out_dir, "labels.csv")) as fh:
        rows = list(csv.DictReader(fh))
    labels = {key: [r[key] for r in rows] for key in (rows[0].keys() if rows else [])}
    arrays = [numpy.load(os.path.join(out_dir, r["file"])) for r in rows]  # "file" is relative to out_dir
    return (numpy.stack(arrays) if arrays else numpy.zeros((0, 0, 0), numpy.float32)), labels
