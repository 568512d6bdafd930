/* lwip/netdb.h for the host build: the system resolver (numeric lab addresses need no DNS). */
#pragma once
#include <netdb.h>
#include "lwip/sockets.h"
#define lwip_getaddrinfo getaddrinfo
#define lwip_freeaddrinfo freeaddrinfo
#define lwip_gethostbyname gethostbyname
