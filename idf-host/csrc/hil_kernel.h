/* The kernel objects' layer (tasks.c, queue.c, event_groups.c, timers.c), above the port: what the
 * drivers use of them beyond FreeRTOS's own API. Not seen by apps. */
#pragma once
#include "hil_port.h"
#include "freertos/queue.h"
#include "freertos/task.h"

/* Waits until `q` holds an item (left in the queue) or `deadline_ns` passes; pdFALSE on timeout. */
BaseType_t hil_queue_wait_until(QueueHandle_t q, uint64_t deadline_ns);
/* With the lock held, never waiting (an ISR's xQueueSendFromISR): false when `q` is full. */
bool hil_queue_send_locked(QueueHandle_t q, const void *item);
