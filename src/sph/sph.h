/* sph.h -- placeholder until the module lands. */
#ifndef RUNOUT_SPH_SPH_H
#define RUNOUT_SPH_SPH_H
#endif
