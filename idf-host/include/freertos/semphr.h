/* semphr.h for the host build: binary and counting semaphores and (recursive) mutexes on the queue core. */
#pragma once
#include "freertos/FreeRTOS.h"
#include "freertos/queue.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef QueueHandle_t SemaphoreHandle_t;
typedef SemaphoreHandle_t xSemaphoreHandle;

QueueHandle_t hil_semaphore_create(UBaseType_t max_count, UBaseType_t initial_count, int kind);
BaseType_t hil_semaphore_take(QueueHandle_t sem, TickType_t ticks, bool recursive);
BaseType_t hil_semaphore_give(QueueHandle_t sem, bool recursive);
UBaseType_t hil_semaphore_count(QueueHandle_t sem);
TaskHandle_t hil_semaphore_holder(QueueHandle_t sem);

#define HIL_SEM_COUNTING 0
#define HIL_SEM_MUTEX 1
#define HIL_SEM_RECURSIVE_MUTEX 2

#define xSemaphoreCreateBinary() hil_semaphore_create(1, 0, HIL_SEM_COUNTING)
#define xSemaphoreCreateCounting(max, initial) hil_semaphore_create((max), (initial), HIL_SEM_COUNTING)
#define xSemaphoreCreateMutex() hil_semaphore_create(1, 1, HIL_SEM_MUTEX)
#define xSemaphoreCreateRecursiveMutex() hil_semaphore_create(1, 1, HIL_SEM_RECURSIVE_MUTEX)
#define vSemaphoreCreateBinary(sem) do { (sem) = hil_semaphore_create(1, 1, HIL_SEM_COUNTING); } while (0)
#define xSemaphoreTake(sem, ticks) hil_semaphore_take((sem), (ticks), false)
#define xSemaphoreGive(sem) hil_semaphore_give((sem), false)
#define xSemaphoreTakeRecursive(sem, ticks) hil_semaphore_take((sem), (ticks), true)
#define xSemaphoreGiveRecursive(sem) hil_semaphore_give((sem), true)
#define xSemaphoreTakeFromISR(sem, woken) hil_semaphore_take((sem), 0, false)
#define xSemaphoreGiveFromISR(sem, woken) hil_semaphore_give((sem), false)
#define uxSemaphoreGetCount(sem) hil_semaphore_count(sem)
#define xSemaphoreGetMutexHolder(sem) hil_semaphore_holder(sem)
#define vSemaphoreDelete(sem) vQueueDelete(sem)

#ifdef __cplusplus
}
#endif
