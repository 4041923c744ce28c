// Public header of travsim_sim: robots, worlds (terrain hfield + robot), controllers, drives,
// capability envelopes.
#pragma once

#include "sim/controller.h"
#include "sim/drive.h"
#include "sim/envelope.h"
#include "sim/robot.h"
#include "sim/world.h"
#include "sim/trial.h"
#include "sim/renderer.h"
