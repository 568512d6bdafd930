#include "parts.h"
const char *part_beta(void) { return "beta"; }
