/* Hello world with a console round trip: the greeting, a counted line per second, and every
 * line written to the console (UART 0) answered with its reverse. */
#include <stdio.h>
#include <string.h>
#include "driver/uart.h"
#include "esp_log.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

static const char *TAG = "hello";

static void reply_task(void *arg) {
    (void)arg;
    char line[64];
    size_t len = 0;
    for (;;) {
        uint8_t byte;
        if (uart_read_bytes(UART_NUM_0, &byte, 1, portMAX_DELAY) != 1) {
            continue;
        }
        if (byte == '\r' || byte == '\n') {
            if (len > 0) {
                char reversed[64];
                for (size_t i = 0; i < len; i++) {
                    reversed[i] = line[len - 1 - i];
                }
                ESP_LOGI(TAG, "got %u bytes, reversed: %.*s", (unsigned)len, (int)len, reversed);
                len = 0;
            }
        } else if (len < sizeof line) {
            line[len++] = (char)byte;
        }
    }
}

void app_main(void) {
    printf("Hello world!\n");
    ESP_ERROR_CHECK(uart_driver_install(UART_NUM_0, 256, 0, 0, NULL, 0));
    xTaskCreate(reply_task, "reply", 4096, NULL, 5, NULL);
    for (int second = 1; second <= 3; second++) {
        vTaskDelay(pdMS_TO_TICKS(1000));
        ESP_LOGI(TAG, "uptime %d s", second);
    }
}
