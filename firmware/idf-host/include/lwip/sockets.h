/* lwip/sockets.h for the host build: the BSD socket API of the host. The blocking calls (connect,
 * accept, recv, recvfrom, send, sendto, select, poll, read) are redirected at link time to wrappers
 * that give up the FreeRTOS CPU token while they block; connect, sendto and bind rewrite lab
 * addresses through HIL_NET_MAP and refuse unmapped non-loopback ones. */
#pragma once
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/types.h>
#include <unistd.h>
#include "lwip/err.h"

#define lwip_socket socket
#define lwip_bind bind
#define lwip_listen listen
#define lwip_accept accept
#define lwip_connect connect
#define lwip_send send
#define lwip_sendto sendto
#define lwip_recv recv
#define lwip_recvfrom recvfrom
#define lwip_read read
#define lwip_write write
#define lwip_close close
#define lwip_shutdown shutdown
#define lwip_select select
#define lwip_poll poll
#define lwip_fcntl fcntl
#define lwip_ioctl ioctl
#define lwip_setsockopt setsockopt
#define lwip_getsockopt getsockopt
#define lwip_getpeername getpeername
#define lwip_getsockname getsockname
#define closesocket(s) close(s)
#define ioctlsocket(s, cmd, argp) ioctl((s), (cmd), (argp))

#ifndef IPADDR_ANY
#define IPADDR_ANY ((u32_t)0x00000000UL)
#endif
#ifndef IPADDR_NONE
#define IPADDR_NONE ((u32_t)0xffffffffUL)
#endif
#ifndef IPADDR_LOOPBACK
#define IPADDR_LOOPBACK ((u32_t)0x7f000001UL)
#endif

static inline char *hil_inet_ntoa_r(const struct in_addr *addr, char *buf, int buflen) {
    return (char *)inet_ntop(AF_INET, addr, buf, (socklen_t)buflen);
}
#define inet_ntoa_r(addr, buf, buflen) hil_inet_ntoa_r(&(addr), (buf), (buflen))
#define inet6_ntoa_r(addr, buf, buflen) ((char *)inet_ntop(AF_INET6, &(addr), (buf), (buflen)))
#define inet6_aton(cp, addr) inet_pton(AF_INET6, (cp), (addr))
