/* terrain.c -- placeholder until the module lands. */
#include "terrain.h"
