/* kernel.c -- placeholder until the module lands. */
#include "kernel.h"
