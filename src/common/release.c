/* release.c -- placeholder until the module lands. */
#include "release.h"
