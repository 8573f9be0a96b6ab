/* neighbours.h -- placeholder until the module lands. */
#ifndef RUNOUT_SPH_NEIGHBOURS_H
#define RUNOUT_SPH_NEIGHBOURS_H
#endif
