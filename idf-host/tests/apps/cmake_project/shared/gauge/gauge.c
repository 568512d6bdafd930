#include "gauge.h"
#ifndef GAUGE_BIG
#define GAUGE_BIG 0
#endif
int gauge_read(void) { return GAUGE_OFFSET + CONFIG_GAUGE_SCALE * 10 + GAUGE_BIG; }
