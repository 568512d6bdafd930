/* sys/socket.h for the host build: as on ESP-IDF, where lwIP's port header
 * (components/lwip/port/esp32xx/include/sys/socket.h) stands in for newlib's and brings
 * lwip/sockets.h — with it fcntl, F_GETFL/F_SETFL, O_NONBLOCK (lwipopts.h includes sys/fcntl.h),
 * ioctl, select, inet_ntoa_r and lwIP's names. The host's own <sys/socket.h> comes first. While
 * glibc's <netinet/in.h> includes this file before defining its addresses (it has begun:
 * _NETINET_IN_H, but INET_ADDRSTRLEN is not there yet), lwip/sockets.h waits for the next
 * inclusion, which needs the host's addresses. */
#include_next <sys/socket.h>
#if !defined(HIL_SYS_SOCKET_LWIP) && !(defined(_NETINET_IN_H) && !defined(INET_ADDRSTRLEN))
#define HIL_SYS_SOCKET_LWIP
#include <net/if.h>
#include "lwip/sockets.h"
#endif
