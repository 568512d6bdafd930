/* Same-tick priority on the real clock: a UART reader (priority 10) and a socket reader
 * (priority 5) are both woken at once — a coordinator puts a byte on the UART and a byte on the
 * socket without giving up the CPU — ROUNDS times; the higher-priority one must run first every
 * time, as on one ESP32 core. The UART is a pty the app opens itself (HIL_UART_2 set before the
 * driver is installed), so nothing outside the app takes part. */
#define _GNU_SOURCE
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>
#include "driver/uart.h"
#include "esp_err.h"
#include "esp_timer.h"
#include "freertos/FreeRTOS.h"
#include "freertos/semphr.h"
#include "freertos/task.h"

#define ROUNDS 10000

static SemaphoreHandle_t done;
static int sock_pair[2];
static unsigned seq, high_seq, low_seq, inversions;

static void uart_reader(void *arg) {
    (void)arg;
    uint8_t b;
    for (;;) {
        if (uart_read_bytes(UART_NUM_2, &b, 1, portMAX_DELAY) != 1) continue;
        high_seq = ++seq;
        xSemaphoreGive(done);
    }
}

static void socket_reader(void *arg) {
    (void)arg;
    uint8_t b;
    for (;;) {
        if (recv(sock_pair[1], &b, 1, 0) != 1) continue;
        low_seq = ++seq;
        xSemaphoreGive(done);
    }
}

void app_main(void) {
    int master = posix_openpt(O_RDWR | O_NOCTTY);
    if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0) {
        printf("no pty\n");
        return;
    }
    setenv("HIL_UART_2", ptsname(master), 1);
    const uart_config_t cfg = {.baud_rate = 115200, .data_bits = UART_DATA_8_BITS, .stop_bits = UART_STOP_BITS_1};
    ESP_ERROR_CHECK(uart_driver_install(UART_NUM_2, 256, 0, 0, NULL, 0));
    ESP_ERROR_CHECK(uart_param_config(UART_NUM_2, &cfg));
    if (socketpair(AF_UNIX, SOCK_STREAM, 0, sock_pair) != 0) {
        printf("no socketpair\n");
        return;
    }
    done = xSemaphoreCreateCounting(2, 0);
    xTaskCreate(uart_reader, "uart_rx", 4096, NULL, 10, NULL);
    xTaskCreate(socket_reader, "robotat", 4096, NULL, 5, NULL);
    vTaskPrioritySet(NULL, 3);
    int64_t t0 = esp_timer_get_time();
    for (int i = 0; i < ROUNDS; i++) {
        /* write(2) is not a blocking point of the runtime: both bytes are out before either
         * reader can run */
        if (write(master, "u", 1) != 1 || write(sock_pair[0], "s", 1) != 1) {
            printf("write failed\n");
            return;
        }
        xSemaphoreTake(done, portMAX_DELAY);
        xSemaphoreTake(done, portMAX_DELAY);
        if (low_seq < high_seq) inversions++;
    }
    printf("same tick: %u inversions in %d rounds, %lld ms\n", inversions, ROUNDS,
           (long long)((esp_timer_get_time() - t0) / 1000));
    fflush(stdout);
    exit(0);
}
