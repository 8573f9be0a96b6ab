#include "rheology.h"
