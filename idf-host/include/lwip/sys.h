/* lwip/sys.h for the host build: lwIP system layer types; time through FreeRTOS ticks. */
#pragma once
#include "lwip/err.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

#define sys_msleep(ms) vTaskDelay(pdMS_TO_TICKS(ms))
#define sys_delay_ms(ms) vTaskDelay(pdMS_TO_TICKS(ms))
static inline u32_t sys_now(void) { return (u32_t)pdTICKS_TO_MS(xTaskGetTickCount()); }
