/* Ends its process on purpose, 20 ms in, with exit(0): a firmware that stops by itself
 * (the rig must call that a crash, as it does for any other status). */
#include <stdio.h>
#include <stdlib.h>
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

static void quitter(void *arg) {
    (void)arg;
    vTaskDelay(2);
    printf("exiting on purpose\n");
    fflush(stdout);
    exit(0);
}

void app_main(void) {
    xTaskCreate(quitter, "quitter", 2048, NULL, 5, NULL);
}
