// Public header of travsim_label: campaigns and their crash-safe trial store.
#pragma once

#include "label/campaign.h"
#include "label/learn.h"
#include "label/figures.h"
#include "label/maps.h"
#include "label/store.h"
