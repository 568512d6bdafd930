/* An app that never ends on its own: one task ticking forever after app_main returns. */
#include <stdio.h>
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

static void ticker(void *arg) {
    (void)arg;
    printf("running\n");
    for (;;) vTaskDelay(pdMS_TO_TICKS(10));
}

void app_main(void) { xTaskCreate(ticker, "ticker", 2048, NULL, 5, NULL); }
