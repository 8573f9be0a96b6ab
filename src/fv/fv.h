#ifndef RUNOUT_FV_H
#define RUNOUT_FV_H
#endif
