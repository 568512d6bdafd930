/* FreeRTOS queue sets (configUSE_QUEUE_SETS, as ESP-IDF builds FreeRTOS): a set over a queue and a
 * binary semaphore; two tasks feed them at ticks 5, 10 and 12; app_main selects from the set and
 * takes from the member it names; adding a non-empty member or one already in a set fails;
 * removing needs it empty; a select with nothing times out with NULL. Lines stamped in ticks. */
#include <stdio.h>
#include "freertos/FreeRTOS.h"
#include "freertos/queue.h"
#include "freertos/semphr.h"
#include "freertos/task.h"

static QueueHandle_t readings;
static SemaphoreHandle_t button;

static void sensor(void *arg) {
    (void)arg;
    for (int v = 1; v <= 2; v++) {
        vTaskDelay(v == 1 ? 5 : 7);
        xQueueSend(readings, &v, 0);
    }
    vTaskDelete(NULL);
}

static void presser(void *arg) {
    (void)arg;
    vTaskDelay(10);
    xSemaphoreGive(button);
    vTaskDelete(NULL);
}

static const char *name_of(QueueSetMemberHandle_t m) {
    return m == readings ? "readings" : m == (QueueSetMemberHandle_t)button ? "button" : m ? "?" : "NULL";
}

void app_main(void) {
    readings = xQueueCreate(2, sizeof(int));
    button = xSemaphoreCreateBinary();
    QueueSetHandle_t set = xQueueCreateSet(2 + 1);
    QueueSetHandle_t other = xQueueCreateSet(1);
    int v = 99;
    xQueueSend(readings, &v, 0);
    printf("%u add non-empty queue: %d\n", (unsigned)xTaskGetTickCount(), (int)xQueueAddToSet(readings, set));
    xQueueReceive(readings, &v, 0);
    printf("%u add queue: %d, semaphore: %d\n", (unsigned)xTaskGetTickCount(), (int)xQueueAddToSet(readings, set),
           (int)xQueueAddToSet(button, set));
    printf("%u add to a second set: %d\n", (unsigned)xTaskGetTickCount(), (int)xQueueAddToSet(readings, other));
    xTaskCreate(sensor, "sensor", 2048, NULL, 3, NULL);
    xTaskCreate(presser, "presser", 2048, NULL, 2, NULL);
    for (int i = 0; i < 3; i++) {
        QueueSetMemberHandle_t m = xQueueSelectFromSet(set, portMAX_DELAY);
        if (m == readings) {
            xQueueReceive(readings, &v, 0);
            printf("%u selected readings: %d\n", (unsigned)xTaskGetTickCount(), v);
        } else {
            printf("%u selected %s, take %d\n", (unsigned)xTaskGetTickCount(), name_of(m),
                   (int)xSemaphoreTake(button, 0));
        }
    }
    TickType_t t0 = xTaskGetTickCount();
    QueueSetMemberHandle_t none = xQueueSelectFromSet(set, 4);
    printf("%u select with nothing: %s after %u ticks\n", (unsigned)xTaskGetTickCount(), name_of(none),
           (unsigned)(xTaskGetTickCount() - t0));
    v = 5;
    xQueueSend(readings, &v, 0);
    printf("%u remove non-empty: %d\n", (unsigned)xTaskGetTickCount(), (int)xQueueRemoveFromSet(readings, set));
    xQueueReceive(readings, &v, 0);
    printf("%u remove from another set: %d, from its own: %d\n", (unsigned)xTaskGetTickCount(),
           (int)xQueueRemoveFromSet(readings, other), (int)xQueueRemoveFromSet(readings, set));
    /* the handle of the item taken without selecting is still in the set */
    printf("%u left in the set: %s\n", (unsigned)xTaskGetTickCount(), name_of(xQueueSelectFromSet(set, 0)));
}
