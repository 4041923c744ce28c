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
    features as _features,
    generate_terrain,
    geometric_labels,
    load_maps,
    load_model,
    load_terrain,
    maps,
    plan,
    render_scene,
    replay,
    robot,
    robots,
    save_terrain,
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
