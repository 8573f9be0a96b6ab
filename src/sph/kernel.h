/* kernel.h -- placeholder until the module lands. */
#ifndef RUNOUT_SPH_KERNEL_H
#define RUNOUT_SPH_KERNEL_H
#endif
