/* output.c -- placeholder until the module lands. */
#include "output.h"
