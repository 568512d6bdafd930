/* esp_wifi_set_ps on either clock: a pose request to the Robotat server every 100 ms and its
 * reply read, in ESP-IDF's default power save (WIFI_PS_MIN_MODEM) for the first 3 s, then with
 * esp_wifi_set_ps(WIFI_PS_NONE); the rig's Wi-Fi link follows the call. The app times each round
 * trip itself (esp_timer) and prints the median of each phase (tests/tests/wifi_link.rs). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "esp_timer.h"
#include "esp_wifi.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"
#include "lwip/sockets.h"

#define REQUESTS 60
#define SWITCH_AT 30

static int by_value(const void *a, const void *b) {
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* The median of `n` round trips (µs), or -1 for none. */
static int64_t median(int64_t *v, int n) {
    if (n == 0) return -1;
    qsort(v, (size_t)n, sizeof *v, by_value);
    return v[n / 2];
}

void app_main(void) {
    printf("invalid mode: %d\n", esp_wifi_set_ps((wifi_ps_type_t)7));
    vTaskDelay(pdMS_TO_TICKS(500));
    int s = socket(AF_INET, SOCK_STREAM, IPPROTO_IP);
    struct sockaddr_in server;
    memset(&server, 0, sizeof server);
    server.sin_family = AF_INET;
    server.sin_port = htons(1883);
    server.sin_addr.s_addr = inet_addr("192.168.50.200");
    if (connect(s, (struct sockaddr *)&server, sizeof server) != 0) {
        printf("connect failed: %s\n", strerror(errno));
        return;
    }
    struct timeval timeout = {.tv_sec = 1, .tv_usec = 0};
    setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    const char request[] = "{\"dst\":1,\"cmd\":1,\"pld\":125}";
    char reply[1024];
    int64_t sleeping[REQUESTS], awake[REQUESTS];
    int sleeping_n = 0, awake_n = 0;
    TickType_t last = xTaskGetTickCount();
    for (int k = 0; k < REQUESTS; k++) {
        if (k == SWITCH_AT) {
            esp_err_t err = esp_wifi_set_ps(WIFI_PS_NONE);
            printf("esp_wifi_set_ps(WIFI_PS_NONE) = %d\n", err);
        }
        int64_t sent = esp_timer_get_time();
        if (send(s, request, strlen(request), 0) < 0) {
            printf("send failed: %s\n", strerror(errno));
            break;
        }
        int n = recv(s, reply, sizeof reply, 0);
        int64_t round_trip = esp_timer_get_time() - sent;
        if (n <= 0) printf("no reply to request %d\n", k);
        else if (k < SWITCH_AT) sleeping[sleeping_n++] = round_trip;
        else awake[awake_n++] = round_trip;
        vTaskDelayUntil(&last, pdMS_TO_TICKS(100));
    }
    close(s);
    long long sleeping_us = median(sleeping, sleeping_n), awake_us = median(awake, awake_n);
    printf("round trip median: modem sleep %lld us, no sleep %lld us\n", sleeping_us, awake_us);
    fflush(stdout);
    /* stay up until the run ends: an app whose last task returns ends the process */
    for (;;) vTaskDelay(portMAX_DELAY);
}
