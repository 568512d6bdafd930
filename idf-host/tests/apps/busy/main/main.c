/* A task that never blocks: on the virtual clock time cannot move past it, and the rig must say
 * which task it is. */
#include <stdio.h>
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

static volatile unsigned long spins;

static void spinner(void *arg) {
    (void)arg;
    vTaskDelay(2);
    printf("spinning from tick %u\n", (unsigned)xTaskGetTickCount());
    fflush(stdout);
    for (;;) spins++;
}

void app_main(void) { xTaskCreate(spinner, "spinner", 2048, NULL, 5, NULL); }
