/* Crashes on purpose in a task, the way HIL_TEST_CRASH says: segv, abort or check. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "esp_err.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

static void crasher(void *arg) {
    const char *mode = arg;
    printf("about to crash: %s\n", mode);
    vTaskDelay(2);
    if (strcmp(mode, "segv") == 0) {
        volatile int *nowhere = NULL;
        *nowhere = 1;
    } else if (strcmp(mode, "check") == 0) {
        ESP_ERROR_CHECK(ESP_ERR_INVALID_ARG);
    } else {
        abort();
    }
    vTaskDelete(NULL);
}

void app_main(void) {
    const char *mode = getenv("HIL_TEST_CRASH");
    xTaskCreate(crasher, "crasher", 2048, (void *)(mode ? mode : "abort"), 5, NULL);
}
