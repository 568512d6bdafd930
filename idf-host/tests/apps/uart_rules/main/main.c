/* ESP-IDF's uart_read_bytes rules, one step each, for the rig (virtual clock) or a pty (real
 * clock): the driver's buffer size checks, the timeout restarted by each chunk, partial returns, the
 * count ending a read with the rest left buffered, a zero timeout, an RX ring buffer overflow (a
 * chunk held back, the 128-byte FIFO overflowing, bytes lost), a flush dropping all of it. Each
 * step starts with a prompt on UART 2 and prints the tick count first. */
#include <stdio.h>
#include <string.h>
#include "driver/uart.h"
#include "esp_err.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

#define PORT UART_NUM_2

static unsigned now(void) { return (unsigned)xTaskGetTickCount(); }

static void prompt(const char *line) { uart_write_bytes(PORT, line, strlen(line)); }

static size_t buffered(void) {
    size_t n = 0;
    uart_get_buffered_data_len(PORT, &n);
    return n;
}

/* Where the bytes of a flood (byte i = i % 256) stop following on, or -1. */
static int first_break(const uint8_t *b, int n) {
    for (int i = 1; i < n; i++)
        if ((uint8_t)(b[i - 1] + 1) != b[i]) return i;
    return -1;
}

static uint8_t big[1024];

void app_main(void) {
    printf("%u install rx 128: %s\n", now(), esp_err_to_name(uart_driver_install(UART_NUM_1, 128, 0, 0, NULL, 0)));
    printf("%u install tx 64: %s\n", now(), esp_err_to_name(uart_driver_install(UART_NUM_1, 256, 64, 0, NULL, 0)));
    const uart_config_t cfg = {.baud_rate = 115200, .data_bits = UART_DATA_8_BITS, .stop_bits = UART_STOP_BITS_1};
    ESP_ERROR_CHECK(uart_driver_install(PORT, 256, 0, 0, NULL, 0));
    ESP_ERROR_CHECK(uart_param_config(PORT, &cfg));
    vTaskDelay(10);

    /* two chunks 100 ms apart, a 200 ms timeout: the second chunk restarts it */
    char buf[32] = {0};
    prompt("chunks\n");
    TickType_t t0 = xTaskGetTickCount();
    int n = uart_read_bytes(PORT, buf, 10, 20);
    printf("%u chunks: %d '%.*s' in %u ticks\n", now(), n, n > 0 ? n : 0, buf, (unsigned)(xTaskGetTickCount() - t0));
    vTaskDelay(8);

    /* six bytes for a read of four: the count ends it, two stay buffered */
    prompt("count\n");
    t0 = xTaskGetTickCount();
    n = uart_read_bytes(PORT, buf, 4, 100);
    printf("%u count: %d '%.*s' in %u ticks, %u left\n", now(), n, n > 0 ? n : 0, buf,
           (unsigned)(xTaskGetTickCount() - t0), (unsigned)buffered());
    for (int i = 0; i < 2; i++) {
        t0 = xTaskGetTickCount();
        n = uart_read_bytes(PORT, buf, 10, 0);
        printf("%u zero: %d '%.*s' in %u ticks\n", now(), n, n > 0 ? n : 0, buf, (unsigned)(xTaskGetTickCount() - t0));
    }
    vTaskDelay(9);

    /* 600 bytes into a 256-byte ring buffer while nobody reads */
    prompt("flood\n");
    vTaskDelay(50);
    printf("%u flood: %u buffered\n", now(), (unsigned)buffered());
    t0 = xTaskGetTickCount();
    n = uart_read_bytes(PORT, big, 10, 0);
    printf("%u zero read while a chunk is held back: %d in %u ticks\n", now(), n, (unsigned)(xTaskGetTickCount() - t0));
    n = uart_read_bytes(PORT, big + 10, sizeof big - 10, 0);
    int brk = first_break(big, n + 10);
    printf("%u then %d more: %d in all, sequence breaks at %d (byte %d), %u left\n", now(), n, n + 10, brk,
           brk >= 0 ? big[brk] : -1, (unsigned)buffered());
    vTaskDelay(9);

    /* another flood, then a flush: the ring buffer, the held-back chunk and the FIFO all go */
    prompt("flood2\n");
    vTaskDelay(50);
    uart_flush_input(PORT);
    n = uart_read_bytes(PORT, big, sizeof big, 0);
    printf("%u after flush: %u buffered, read %d\n", now(), (unsigned)buffered(), n);
    printf("%u done\n", now());
}
