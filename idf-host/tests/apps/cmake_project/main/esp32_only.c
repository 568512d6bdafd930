#include "parts.h"
const char *esp32_only(void) { return "esp32"; }
