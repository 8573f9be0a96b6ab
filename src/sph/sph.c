/* sph.c -- placeholder until the module lands. */
#include "sph.h"
