/* Task statistics, run by tests/task_stats.rs on both clocks: a task that computes (a fixed amount
 * of work, no clock polling) then blocks, one blocked on a queue, one delaying; then
 * uxTaskGetNumberOfTasks, uxTaskGetSystemState (one line per task: number, name, state, priority,
 * run-time counter in µs), the total run time, vTaskList and vTaskGetRunTimeStats. */
#include <inttypes.h>
#include <stdio.h>
#include <string.h>
#include "freertos/FreeRTOS.h"
#include "freertos/queue.h"
#include "freertos/task.h"

static volatile uint64_t sink;

static void worker(void *arg) {
    (void)arg;
    uint64_t x = 1;
    for (uint32_t i = 0; i < 60u * 1000u * 1000u; i++) x = x * 6364136223846793005ull + 1442695040888963407ull;
    sink = x;
    vTaskDelay(200);
    vTaskDelete(NULL);
}

static void waiter(void *arg) {
    QueueHandle_t q = arg;
    int item;
    xQueueReceive(q, &item, portMAX_DELAY);
    vTaskDelete(NULL);
}

static void sleeper(void *arg) {
    (void)arg;
    vTaskDelay(100);
    vTaskDelete(NULL);
}

void app_main(void) {
    QueueHandle_t q = xQueueCreate(1, sizeof(int));
    xTaskCreate(worker, "worker", 4096, NULL, 3, NULL);
    xTaskCreate(waiter, "waiter", 4096, q, 4, NULL);
    xTaskCreate(sleeper, "sleeper", 4096, NULL, 2, NULL);
    vTaskDelay(50); /* the worker computes, then every other task is blocked */
    UBaseType_t n = uxTaskGetNumberOfTasks();
    printf("tasks %u\n", (unsigned)n);
    TaskStatus_t status[8];
    configRUN_TIME_COUNTER_TYPE total = 0;
    printf("too small: %u\n", (unsigned)uxTaskGetSystemState(status, n - 1, &total));
    UBaseType_t got = uxTaskGetSystemState(status, 8, &total);
    static const char *states[] = {"running", "ready", "blocked", "suspended", "deleted"};
    for (UBaseType_t i = 0; i < got; i++)
        printf("task %u %s %s prio %u/%u hwm %u runtime %" PRIu32 "\n", (unsigned)status[i].xTaskNumber,
               status[i].pcTaskName, states[status[i].eCurrentState], (unsigned)status[i].uxCurrentPriority,
               (unsigned)status[i].uxBasePriority, (unsigned)status[i].usStackHighWaterMark, status[i].ulRunTimeCounter);
    printf("total %" PRIu32 "\n", total);
    static char buffer[1024];
    vTaskList(buffer);
    printf("list:\n%s", buffer);
    vTaskGetRunTimeStats(buffer);
    printf("stats:\n%s", buffer);
    printf("done\n");
    fflush(stdout);
    xQueueSend(q, &(int){1}, 0); /* the waiter ends; the others end by themselves, then the app */
}
