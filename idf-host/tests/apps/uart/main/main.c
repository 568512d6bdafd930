/* UART on a pty: a device per UART_NUM_n from HIL_UART_<n>, reads that wait for the count or the
 * timeout, the CPU given to other tasks while a read waits, buffered length and flush. */
#include <stdio.h>
#include <string.h>
#include "driver/uart.h"
#include "esp_err.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

static volatile int background_runs;

static void background(void *arg) {
    (void)arg;
    for (;;) {
        background_runs++;
        vTaskDelay(1);
    }
}

static void say(const char *line) { uart_write_bytes(UART_NUM_2, line, strlen(line)); }

void app_main(void) {
    printf("uart1 without device: %s\n", esp_err_to_name(uart_driver_install(UART_NUM_1, 1024, 0, 0, NULL, 0)));
    const uart_config_t cfg = {
        .baud_rate = 115200,
        .data_bits = UART_DATA_8_BITS,
        .parity = UART_PARITY_DISABLE,
        .stop_bits = UART_STOP_BITS_1,
        .flow_ctrl = UART_HW_FLOWCTRL_DISABLE,
        .source_clk = UART_SCLK_APB,
    };
    ESP_ERROR_CHECK(uart_driver_install(UART_NUM_2, 2048, 0, 0, NULL, 0));
    ESP_ERROR_CHECK(uart_param_config(UART_NUM_2, &cfg));
    ESP_ERROR_CHECK(uart_set_pin(UART_NUM_2, 17, 16, UART_PIN_NO_CHANGE, UART_PIN_NO_CHANGE));
    xTaskCreate(background, "background", 2048, NULL, 0, NULL);

    char buf[32];
    say("ready\n"); /* the test answers with 3 bytes: fewer than asked, so the timeout ends the read */
    TickType_t t0 = xTaskGetTickCount();
    int before = background_runs;
    int n = uart_read_bytes(UART_NUM_2, buf, 10, pdMS_TO_TICKS(200));
    TickType_t ticks = xTaskGetTickCount() - t0;
    printf("short read %d bytes '%.*s' in %u ticks, background ran %d times\n", n, n > 0 ? n : 0, buf,
           (unsigned)ticks, background_runs - before);

    say("send10\n"); /* the test answers with 10 bytes at once: the count ends the read */
    t0 = xTaskGetTickCount();
    n = uart_read_bytes(UART_NUM_2, buf, 10, pdMS_TO_TICKS(1000));
    ticks = xTaskGetTickCount() - t0;
    printf("full read %d bytes '%.*s' in %s\n", n, n > 0 ? n : 0, buf, ticks < 50 ? "less than the timeout" : "the timeout");

    say("buffer\n"); /* the test sends 4 bytes that wait in the buffer */
    size_t buffered = 0;
    for (int i = 0; i < 100 && buffered < 4; i++) {
        vTaskDelay(1);
        uart_get_buffered_data_len(UART_NUM_2, &buffered);
    }
    uart_flush_input(UART_NUM_2);
    size_t after = 99;
    uart_get_buffered_data_len(UART_NUM_2, &after);
    printf("buffered %u, after flush %u\n", (unsigned)buffered, (unsigned)after);
    n = uart_read_bytes(UART_NUM_2, buf, 4, 0);
    printf("non-blocking read %d\n", n);
    printf("done\n");
    vTaskDelay(portMAX_DELAY);
}
