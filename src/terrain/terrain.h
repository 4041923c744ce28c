// Public header of travsim_terrain: heightmaps, raster I/O, generators, tiles and features,
// geometric labels. See heightmap.h for the grid and frame conventions.
#pragma once

#include "terrain/features.h"
#include "terrain/generators.h"
#include "terrain/geometric_labels.h"
#include "terrain/heightmap.h"
#include "terrain/raster_io.h"
