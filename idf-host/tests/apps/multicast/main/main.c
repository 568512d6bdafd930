/* IPv4 multicast as the ESP-IDF examples use it: lwIP's address helpers on a group address, a
 * socket bound to the group's port that sets IP_MULTICAST_TTL/_LOOP/_IF (the interface from
 * esp_netif_get_ip_info) and joins the group; it hears its own datagram (loop on) and the rig's,
 * a socket on the same port that did not join hears neither, and after IP_DROP_MEMBERSHIP the
 * member hears the rig no more; a socket that set no option sends to the group as well. */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include "esp_event.h"
#include "esp_netif.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"
#include "lwip/sockets.h"
#include "nvs_flash.h"
#include "protocol_examples_common.h"

#define GROUP "232.10.11.12"
#define PORT 3333

static const char *errno_name(int e) {
    switch (e) {
    case EAGAIN: return "EAGAIN";
    case EADDRNOTAVAIL: return "EADDRNOTAVAIL";
    default: return strerror(e);
    }
}

static void print_rc(const char *what, int rc) {
    if (rc < 0) printf("%s: %d %s\n", what, rc, errno_name(errno));
    else printf("%s: %d\n", what, rc);
}

static int bound_socket(void) {
    int s = socket(PF_INET, SOCK_DGRAM, IPPROTO_IP);
    struct sockaddr_in a = {.sin_family = PF_INET, .sin_port = htons(PORT), .sin_addr.s_addr = htonl(INADDR_ANY)};
    print_rc("bind", bind(s, (struct sockaddr *)&a, sizeof a));
    return s;
}

/* One datagram within `ms`, printed with its source address. */
static void hear(const char *who, int s, int ms) {
    struct timeval tv = {.tv_sec = ms / 1000, .tv_usec = (ms % 1000) * 1000};
    setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    char buf[64];
    struct sockaddr_in from;
    socklen_t len = sizeof from;
    int n = recvfrom(s, buf, sizeof buf, 0, (struct sockaddr *)&from, &len);
    if (n < 0) print_rc(who, n);
    else printf("%s: '%.*s' from %s\n", who, n, buf, inet_ntoa(from.sin_addr));
}

void app_main(void) {
    ESP_ERROR_CHECK(nvs_flash_init());
    ESP_ERROR_CHECK(esp_netif_init());
    ESP_ERROR_CHECK(esp_event_loop_create_default());
    ESP_ERROR_CHECK(example_connect());

    /* lwIP's helpers on the group address; inet_aton takes the s_addr, as the example passes it */
    struct ip_mreq imreq = {0};
    printf("inet_aton: %d\n", inet_aton(GROUP, &imreq.imr_multiaddr.s_addr));
    printf("group %s multicast %d %d\n", inet_ntoa(imreq.imr_multiaddr.s_addr),
           IP_MULTICAST(ntohl(imreq.imr_multiaddr.s_addr)) != 0, IN_MULTICAST(ntohl(inet_addr(GROUP))) != 0);
    ip4_addr_t g;
    IP4_ADDR(&g, 232, 10, 11, 12);
    printf("ip4_addr %u.%u.%u.%u multicast %d, 192.168.50.1 %d\n", ip4_addr1(&g), ip4_addr2(&g), ip4_addr3(&g),
           ip4_addr4(&g), ip4_addr_ismulticast(&g), IP_MULTICAST(ntohl(inet_addr("192.168.50.1"))) != 0);

    esp_netif_ip_info_t ip_info = {0};
    ESP_ERROR_CHECK(esp_netif_get_ip_info(get_example_netif(), &ip_info));
    struct in_addr iaddr;
    inet_addr_from_ip4addr(&iaddr, &ip_info.ip);
    imreq.imr_interface = iaddr;
    printf("interface %s\n", inet_ntoa(iaddr));

    int member = bound_socket();
    uint8_t ttl = 3, loop = 1;
    print_rc("ttl", setsockopt(member, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl));
    print_rc("loop", setsockopt(member, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop));
    print_rc("if", setsockopt(member, IPPROTO_IP, IP_MULTICAST_IF, &iaddr, sizeof iaddr));
    print_rc("join", setsockopt(member, IPPROTO_IP, IP_ADD_MEMBERSHIP, &imreq, sizeof imreq));
    int other = bound_socket(); /* the same port, no membership */

    uint8_t got_ttl = 0xff, got_loop = 0xff;
    struct in_addr got_if = {0};
    socklen_t l1 = sizeof got_ttl, l2 = sizeof got_loop, l3 = sizeof got_if;
    getsockopt(member, IPPROTO_IP, IP_MULTICAST_TTL, &got_ttl, &l1);
    getsockopt(member, IPPROTO_IP, IP_MULTICAST_LOOP, &got_loop, &l2);
    getsockopt(member, IPPROTO_IP, IP_MULTICAST_IF, &got_if, &l3);
    printf("options: ttl %u loop %u if %s\n", got_ttl, got_loop, inet_ntoa(got_if));

    struct sockaddr_in to = {.sin_family = PF_INET, .sin_port = htons(PORT)};
    inet_aton(GROUP, &to.sin_addr.s_addr);
    print_rc("send", (int)sendto(member, "hello group", 11, 0, (struct sockaddr *)&to, sizeof to));
    hear("own", member, 1000);
    printf("waiting for the group\n");
    hear("member", member, 5000);
    hear("not joined", other, 10);

    print_rc("leave", setsockopt(member, IPPROTO_IP, IP_DROP_MEMBERSHIP, &imreq, sizeof imreq));
    print_rc("leave again", setsockopt(member, IPPROTO_IP, IP_DROP_MEMBERSHIP, &imreq, sizeof imreq));
    printf("waiting after leaving\n");
    hear("after leaving", member, 1000);
    close(member);
    close(other);

    /* a socket that set no multicast option sends to the group too */
    int plain = socket(PF_INET, SOCK_DGRAM, IPPROTO_IP);
    print_rc("plain send", (int)sendto(plain, "plain", 5, 0, (struct sockaddr *)&to, sizeof to));
    l1 = sizeof got_ttl;
    getsockopt(plain, IPPROTO_IP, IP_MULTICAST_TTL, &got_ttl, &l1);
    printf("plain ttl %u\n", got_ttl);
    close(plain);
    printf("done\n");
}
