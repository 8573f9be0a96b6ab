/* kernel.c -- SPH kernel tables (see kernel.h). */
#include "kernel.h"

const sph_kernel *sph_kernel_get(sph_kernel_kind k)
{
  switch (k) {
  case SPH_KERNEL_CUBIC: return &sph_kernel_table[0];
  case SPH_KERNEL_WENDLAND: return &sph_kernel_table[1];
  }
  return NULL;
}
