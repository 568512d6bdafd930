/* lwip/inet.h for the host build: address conversion. */
#pragma once
#include "lwip/sockets.h"
