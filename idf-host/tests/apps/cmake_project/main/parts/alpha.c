#include "parts.h"
const char *part_alpha(void) { return "alpha"; }
