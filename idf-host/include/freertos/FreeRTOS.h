/* FreeRTOS.h for the host build of ESP-IDF apps: types, configuration and port macros.
 * Tasks are pthreads scheduled like FreeRTOS on one core (see idf-host/README.md). */
#pragma once
#include <assert.h>
#include <stdint.h>
#include <stddef.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>
#include "sdkconfig.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef int BaseType_t;
typedef unsigned int UBaseType_t;
typedef uint32_t TickType_t;
typedef uint32_t StackType_t;

#define configTICK_RATE_HZ ((TickType_t)CONFIG_FREERTOS_HZ)
#define configMAX_PRIORITIES 25
#define configMINIMAL_STACK_SIZE 768
#define configMAX_TASK_NAME_LEN 16
#define configASSERT(x) do { if (!(x)) hil_assert_failed(__FILE__, __LINE__, #x); } while (0)

#define portMAX_DELAY ((TickType_t)0xffffffffUL)
#define portTICK_PERIOD_MS ((TickType_t)(1000 / configTICK_RATE_HZ))
#define portTICK_RATE_MS portTICK_PERIOD_MS
#define portNUM_PROCESSORS 1
#define portBASE_TYPE int
#define portSTACK_TYPE uint32_t
#define portYIELD() taskYIELD()
#define portYIELD_FROM_ISR(x) ((void)(x))
#define portEND_SWITCHING_ISR(x) ((void)(x))

#define pdFALSE ((BaseType_t)0)
#define pdTRUE ((BaseType_t)1)
#define pdPASS pdTRUE
#define pdFAIL pdFALSE
#define errQUEUE_EMPTY ((BaseType_t)0)
#define errQUEUE_FULL ((BaseType_t)0)
#define errCOULD_NOT_ALLOCATE_REQUIRED_MEMORY (-1)

#define pdMS_TO_TICKS(xTimeInMs) ((TickType_t)(((uint64_t)(xTimeInMs) * (uint64_t)configTICK_RATE_HZ) / 1000U))
#define pdTICKS_TO_MS(xTicks) ((TickType_t)(((uint64_t)(xTicks) * 1000U) / (uint64_t)configTICK_RATE_HZ))

/* Spinlocks and critical sections: one task runs at a time, so these only mark intent. */
typedef struct { uint32_t owner; uint32_t count; } portMUX_TYPE;
typedef portMUX_TYPE spinlock_t;
#define portMUX_INITIALIZER_UNLOCKED { 0, 0 }
#define SPINLOCK_INITIALIZER portMUX_INITIALIZER_UNLOCKED
#define portENTER_CRITICAL(mux) ((void)(mux))
#define portEXIT_CRITICAL(mux) ((void)(mux))
#define portENTER_CRITICAL_ISR(mux) ((void)(mux))
#define portEXIT_CRITICAL_ISR(mux) ((void)(mux))
#define portENTER_CRITICAL_SAFE(mux) ((void)(mux))
#define portEXIT_CRITICAL_SAFE(mux) ((void)(mux))
#define portDISABLE_INTERRUPTS() ((void)0)
#define portENABLE_INTERRUPTS() ((void)0)
#define spinlock_initialize(mux) ((void)(mux))
#define portMUX_INITIALIZE(mux) ((void)(mux))

#define IRAM_ATTR
#define DRAM_ATTR
#define RTC_DATA_ATTR
#define RTC_NOINIT_ATTR
#define EXT_RAM_ATTR
#define IRAM_ATTR_ISR

#define BIT31 0x80000000u
#define BIT30 0x40000000u
#define BIT29 0x20000000u
#define BIT28 0x10000000u
#define BIT27 0x08000000u
#define BIT26 0x04000000u
#define BIT25 0x02000000u
#define BIT24 0x01000000u
#define BIT23 0x00800000u
#define BIT22 0x00400000u
#define BIT21 0x00200000u
#define BIT20 0x00100000u
#define BIT19 0x00080000u
#define BIT18 0x00040000u
#define BIT17 0x00020000u
#define BIT16 0x00010000u
#define BIT15 0x00008000u
#define BIT14 0x00004000u
#define BIT13 0x00002000u
#define BIT12 0x00001000u
#define BIT11 0x00000800u
#define BIT10 0x00000400u
#define BIT9 0x00000200u
#define BIT8 0x00000100u
#define BIT7 0x00000080u
#define BIT6 0x00000040u
#define BIT5 0x00000020u
#define BIT4 0x00000010u
#define BIT3 0x00000008u
#define BIT2 0x00000004u
#define BIT1 0x00000002u
#define BIT0 0x00000001u
#ifndef BIT
#define BIT(nr) (1UL << (nr))
#endif
#ifndef BIT64
#define BIT64(nr) (1ULL << (nr))
#endif

void hil_assert_failed(const char *file, int line, const char *expr) __attribute__((noreturn));

#ifdef __cplusplus
}
#endif
