#include "fv.h"
