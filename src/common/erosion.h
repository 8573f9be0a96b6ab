/* erosion.h -- placeholder until the module lands. */
#ifndef RUNOUT_EROSION_H
#define RUNOUT_EROSION_H
#endif
