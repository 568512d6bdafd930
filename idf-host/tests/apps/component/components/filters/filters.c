#include "filters.h"
double filters_smooth(double previous, double sample) { return previous + 0.25 * (sample - previous); }
