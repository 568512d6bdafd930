/* Scheduling checks: run-before-return for higher-priority tasks, creator's locals, priority
 * order at blocking points, tick counts of vTaskDelay and the drift-free vTaskDelayUntil. */
#include <stdio.h>
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"
#include "esp_timer.h"

static void high_task(void *arg) {
    int *local = arg; /* points to app_main's stack: valid only because we run first */
    printf("high started with %d\n", *local);
    *local = 99;
    vTaskDelete(NULL);
}

static void low_task(void *arg) {
    (void)arg;
    printf("low started\n");
    vTaskDelete(NULL);
}

static int order[8];
static int order_len;

static TickType_t ranked_start;

static void ranked(void *arg) {
    int rank = (int)(intptr_t)arg;
    TickType_t wake = ranked_start;
    vTaskDelayUntil(&wake, pdMS_TO_TICKS(50)); /* all wake at the same tick */
    order[order_len++] = rank;
    vTaskDelete(NULL);
}

static void delays(void *arg) {
    (void)arg;
    TickType_t t0 = xTaskGetTickCount();
    vTaskDelay(pdMS_TO_TICKS(100));
    TickType_t t1 = xTaskGetTickCount();
    printf("delay 100 ms = %u ticks\n", (unsigned)(t1 - t0));
    TickType_t last = xTaskGetTickCount();
    TickType_t start = last;
    int64_t busy_us = 0;
    for (int i = 0; i < 10; i++) {
        int64_t b0 = esp_timer_get_time();
        while (esp_timer_get_time() - b0 < 30000) {
        } /* 30 ms of work per period */
        busy_us += esp_timer_get_time() - b0;
        vTaskDelayUntil(&last, pdMS_TO_TICKS(50));
    }
    printf("delay_until 10 x 5 ticks = %u ticks (last advanced %u)\n", (unsigned)(xTaskGetTickCount() - start),
           (unsigned)(last - start));
    printf("tick period %u ms, pdMS_TO_TICKS(1000) = %u\n", (unsigned)portTICK_PERIOD_MS, (unsigned)pdMS_TO_TICKS(1000));
    printf("done\n");
    vTaskDelete(NULL);
}

void app_main(void) {
    int local = 7;
    xTaskCreate(high_task, "high", 2048, &local, 5, NULL);
    printf("after high create local=%d\n", local);
    xTaskCreate(low_task, "low", 2048, NULL, 0, NULL);
    printf("after low create\n");
    vTaskDelay(1); /* low runs now */
    ranked_start = xTaskGetTickCount();
    for (int rank = 1; rank <= 4; rank++) xTaskCreate(ranked, "ranked", 2048, (void *)(intptr_t)rank, 2 + rank, NULL);
    vTaskDelay(pdMS_TO_TICKS(100));
    printf("wake order:");
    for (int i = 0; i < order_len; i++) printf(" %d", order[i]);
    printf("\n");
    xTaskCreate(delays, "delays", 2048, NULL, 3, NULL);
    printf("app_main returns\n");
}
