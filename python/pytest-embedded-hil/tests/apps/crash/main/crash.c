/* Greets, then dereferences NULL in a task of its own. */
#include <stdio.h>
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

static void crasher(void *arg) {
    (void)arg;
    printf("about to crash\n");
    vTaskDelay(pdMS_TO_TICKS(100));
    volatile int *nowhere = NULL;
    *nowhere = 1;
    vTaskDelete(NULL);
}

void app_main(void) {
    printf("crash app started\n");
    xTaskCreate(crasher, "crasher", 2048, NULL, 5, NULL);
}
