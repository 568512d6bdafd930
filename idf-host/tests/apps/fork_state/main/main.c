/* What a run could inherit from the run before it in the same process: a constructor's count,
 * globals, the heap, the environment, descriptors, the C library's state. It prints them, then
 * changes every one; a run forked from a fork server prints exactly what a fresh process does.
 * HIL_TEST_MODE=spin: after printing, a task that never blocks (a run the rig stops after its
 * busy limit). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "esp_random.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

static int constructed;
static int counted = 7;
static char *left_on_heap;

__attribute__((constructor)) static void count_construction(void) { constructed++; }

static void spinner(void *arg) {
    (void)arg;
    for (volatile unsigned long n = 0;; n++) {
    }
}

static void ticker(void *arg) {
    (void)arg;
    for (;;) vTaskDelay(pdMS_TO_TICKS(100));
}

void app_main(void) {
    const char *mark = getenv("HIL_TEST_FORK_MARK");
    FILE *null = fopen("/dev/null", "w");
    printf("constructed %d counted %d heap %s mark %s fd %d random %08x rand %d\n", constructed, counted,
           left_on_heap ? left_on_heap : "none", mark ? mark : "unset", null ? fileno(null) : -1,
           (unsigned)esp_random(), rand());
    fflush(stdout);
    constructed += 10;
    counted += 10;
    left_on_heap = strdup("left by the run before");
    setenv("HIL_TEST_FORK_MARK", "set by the run before", 1);
    srand(99);
    const char *mode = getenv("HIL_TEST_MODE");
    bool spin = mode && strcmp(mode, "spin") == 0;
    xTaskCreate(spin ? spinner : ticker, spin ? "spinner" : "ticker", 2048, NULL, 5, NULL);
}
