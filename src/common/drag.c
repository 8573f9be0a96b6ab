/* drag.c -- placeholder until the module lands. */
#include "drag.h"
