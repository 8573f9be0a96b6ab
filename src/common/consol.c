/* consol.c -- placeholder until the module lands. */
#include "consol.h"
