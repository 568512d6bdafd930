/* Sockets with HIL_NET_MAP: mapped connect, sendto and bind; unmapped lab addresses refused;
 * a task blocked in recv gives the CPU to others. */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"
#include "lwip/err.h"
#include "lwip/sockets.h"
#include "lwip/sys.h"

static void background(void *arg) {
    (void)arg;
    printf("background ran\n");
    vTaskDelete(NULL);
}

static struct sockaddr_in lab(const char *ip, int port) {
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = inet_addr(ip);
    return a;
}

static const char *errno_name(int e) { return e == ENETUNREACH ? "ENETUNREACH" : strerror(e); }

void app_main(void) {
    int s = socket(AF_INET, SOCK_STREAM, IPPROTO_IP);
    struct sockaddr_in robotat = lab("192.168.50.200", 1883);
    printf("connect mapped: %d\n", connect(s, (struct sockaddr *)&robotat, sizeof robotat));
    send(s, "hello", 5, 0);
    xTaskCreate(background, "background", 2048, NULL, 0, NULL); /* lower priority: waits for the CPU */
    char buf[32];
    int n = recv(s, buf, sizeof buf, 0);
    printf("recv %d '%.*s'\n", n, n > 0 ? n : 0, buf);
    closesocket(s);

    int s2 = socket(AF_INET, SOCK_STREAM, IPPROTO_IP);
    struct sockaddr_in other = lab("192.168.50.7", 80);
    int r = connect(s2, (struct sockaddr *)&other, sizeof other);
    printf("connect unmapped: %d %s\n", r, errno_name(errno));
    close(s2);

    int u = socket(AF_INET, SOCK_DGRAM, IPPROTO_IP);
    struct sockaddr_in monitor = lab("192.168.50.116", 8888);
    printf("sendto mapped: %d\n", (int)sendto(u, "telemetry", 9, 0, (struct sockaddr *)&monitor, sizeof monitor));
    struct sockaddr_in dns = lab("8.8.8.8", 53);
    r = (int)sendto(u, "x", 1, 0, (struct sockaddr *)&dns, sizeof dns);
    printf("sendto unmapped: %d %s\n", r, errno_name(errno));
    close(u);

    int l = socket(AF_INET, SOCK_STREAM, IPPROTO_IP);
    struct sockaddr_in any = lab("0.0.0.0", 5005);
    printf("bind mapped: %d\n", bind(l, (struct sockaddr *)&any, sizeof any));
    listen(l, 1);
    printf("listening on 5005\n");
    int c = accept(l, NULL, NULL);
    n = recv(c, buf, sizeof buf, 0);
    printf("server got %d '%.*s'\n", n, n > 0 ? n : 0, buf);
    close(c);
    close(l);
    printf("done\n");
}
