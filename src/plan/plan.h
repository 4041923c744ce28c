// Public header of travsim_plan: graph planners, the OMPL adapter, routes, comparison and replay.
#pragma once

#include "plan/continuous.h"
#include "plan/graph.h"
#include "plan/route.h"
