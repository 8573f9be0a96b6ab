/* neighbours.c -- placeholder until the module lands. */
#include "neighbours.h"
