/* erosion.c -- placeholder until the module lands. */
#include "erosion.h"
