/* netdb.h for the host build: as on ESP-IDF, where lwIP's port header
 * (components/lwip/port/include/netdb.h) stands in for newlib's and brings lwip/netdb.h (the
 * host's resolver and lwip/sockets.h). The host's own <netdb.h> comes first. */
#pragma once
#include_next <netdb.h>
#include "lwip/netdb.h"
