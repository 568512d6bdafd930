/* Event groups, queues, semaphores, mutexes and notifications: each check prints one line. */
#include <stdio.h>
#include "freertos/FreeRTOS.h"
#include "freertos/event_groups.h"
#include "freertos/queue.h"
#include "freertos/semphr.h"
#include "freertos/task.h"

static EventGroupHandle_t group;
static QueueHandle_t queue;
static SemaphoreHandle_t sem, mutex;
static TaskHandle_t main_handle;

static void bits_waiter(void *arg) {
    (void)arg;
    EventBits_t got = xEventGroupWaitBits(group, BIT0 | BIT1, pdTRUE, pdTRUE, portMAX_DELAY);
    printf("waiter woke with 0x%x\n", (unsigned)got);
    vTaskDelete(NULL);
}

static void low_bits_waiter(void *arg) {
    (void)arg;
    EventBits_t got = xEventGroupWaitBits(group, BIT3, pdFALSE, pdFALSE, portMAX_DELAY);
    printf("low waiter saw 0x%x\n", (unsigned)got);
    vTaskDelete(NULL);
}

static void consumer(void *arg) {
    (void)arg;
    int item;
    for (int i = 0; i < 4; i++) {
        xQueueReceive(queue, &item, portMAX_DELAY);
        printf("consumer got %d\n", item);
    }
    vTaskDelete(NULL);
}

static void sem_taker(void *arg) {
    (void)arg;
    BaseType_t got = xSemaphoreTake(sem, portMAX_DELAY);
    printf("taker got semaphore %d\n", (int)got);
    vTaskDelete(NULL);
}

static void mutex_contender(void *arg) {
    (void)arg;
    printf("contender waits for mutex\n");
    xSemaphoreTake(mutex, portMAX_DELAY);
    printf("contender has mutex\n");
    xSemaphoreGive(mutex);
    vTaskDelete(NULL);
}

static void notifier(void *arg) {
    (void)arg;
    xTaskNotifyGive(main_handle);
    xTaskNotifyGive(main_handle);
    vTaskDelete(NULL);
}

void app_main(void) {
    main_handle = xTaskGetCurrentTaskHandle();
    group = xEventGroupCreate();
    xTaskCreate(bits_waiter, "waiter", 2048, NULL, 5, NULL);
    xEventGroupSetBits(group, BIT0);
    printf("set BIT0, bits 0x%x\n", (unsigned)xEventGroupGetBits(group));
    EventBits_t after = xEventGroupSetBits(group, BIT1);
    printf("set BIT1 returned 0x%x\n", (unsigned)after);

    TickType_t t0 = xTaskGetTickCount();
    EventBits_t timed = xEventGroupWaitBits(group, BIT2, pdFALSE, pdTRUE, 5);
    printf("wait BIT2 timed out with 0x%x after %u ticks\n", (unsigned)timed, (unsigned)(xTaskGetTickCount() - t0));

    /* a lower-priority waiter is satisfied by SetBits even if the bit is cleared before it runs */
    xTaskCreate(low_bits_waiter, "low_waiter", 2048, NULL, 0, NULL);
    vTaskDelay(1);
    xEventGroupSetBits(group, BIT3);
    xEventGroupClearBits(group, BIT3);
    vTaskDelay(2);

    queue = xQueueCreate(2, sizeof(int));
    int v = 1;
    printf("send 1: %d\n", (int)xQueueSend(queue, &v, 0));
    v = 2;
    printf("send 2: %d\n", (int)xQueueSend(queue, &v, 0));
    v = 3;
    BaseType_t sent = xQueueSend(queue, &v, 0);
    printf("send 3 to full queue: %d, waiting %u\n", (int)sent, (unsigned)uxQueueMessagesWaiting(queue));
    v = 0;
    xQueuePeek(queue, &v, 0);
    printf("peek %d\n", v);
    xQueueReceive(queue, &v, 0);
    v = 9;
    xQueueSendToFront(queue, &v, 0);
    xTaskCreate(consumer, "consumer", 2048, NULL, 4, NULL); /* drains 9 then 2, then waits */
    v = 4;
    xQueueSend(queue, &v, 0); /* consumer runs before this returns */
    printf("sent 4\n");
    v = 5;
    xQueueSend(queue, &v, 0);
    t0 = xTaskGetTickCount();
    BaseType_t received = xQueueReceive(queue, &v, 3);
    printf("receive on empty: %d after %u ticks\n", (int)received, (unsigned)(xTaskGetTickCount() - t0));

    sem = xSemaphoreCreateBinary();
    printf("take empty binary: %d\n", (int)xSemaphoreTake(sem, 0));
    xTaskCreate(sem_taker, "taker", 2048, NULL, 6, NULL);
    printf("giving\n");
    xSemaphoreGive(sem);
    printf("given\n");
    SemaphoreHandle_t counting = xSemaphoreCreateCounting(3, 1);
    xSemaphoreGive(counting);
    xSemaphoreGive(counting);
    BaseType_t given = xSemaphoreGive(counting);
    printf("counting give past max: %d, count %u\n", (int)given, (unsigned)uxSemaphoreGetCount(counting));

    mutex = xSemaphoreCreateMutex();
    xSemaphoreTake(mutex, portMAX_DELAY);
    xTaskCreate(mutex_contender, "contender", 2048, NULL, 7, NULL);
    printf("holder is main: %d\n", xSemaphoreGetMutexHolder(mutex) == main_handle);
    printf("releasing mutex\n");
    xSemaphoreGive(mutex);
    printf("released mutex\n");
    SemaphoreHandle_t rec = xSemaphoreCreateRecursiveMutex();
    xSemaphoreTakeRecursive(rec, 0);
    printf("recursive take again: %d\n", (int)xSemaphoreTakeRecursive(rec, 0));
    xSemaphoreGiveRecursive(rec);
    printf("still held after one give: %d\n", xSemaphoreGetMutexHolder(rec) == main_handle);
    xSemaphoreGiveRecursive(rec);
    printf("free after two gives: %d\n", xSemaphoreGetMutexHolder(rec) == NULL);

    xTaskCreate(notifier, "notifier", 2048, NULL, 2, NULL);
    printf("notified %u\n", (unsigned)ulTaskNotifyTake(pdTRUE, pdMS_TO_TICKS(100)));
    printf("done\n");
}
