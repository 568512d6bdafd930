/* timers.h for the host build: FreeRTOS software timers, run by the timer service task ("Tmr Svc",
 * CONFIG_FREERTOS_TIMER_TASK_PRIORITY) through its command queue, as FreeRTOS 10.5.1's timers.c
 * (ESP-IDF 5.2) does. Times are ticks of the clock the app runs on (real or virtual). */
#pragma once
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct tmrTimerControl *TimerHandle_t;
typedef TimerHandle_t xTimerHandle;
typedef void (*TimerCallbackFunction_t)(TimerHandle_t timer);
typedef void (*PendedFunction_t)(void *param1, uint32_t param2);

/* Storage for xTimerCreateStatic (at least the size of the runtime's timer). */
typedef struct {
    void *opaque[12];
} StaticTimer_t;

/* FreeRTOS's command identifiers (timers.h) */
#define tmrCOMMAND_EXECUTE_CALLBACK_FROM_ISR ((BaseType_t)-2)
#define tmrCOMMAND_EXECUTE_CALLBACK ((BaseType_t)-1)
#define tmrCOMMAND_START_DONT_TRACE ((BaseType_t)0)
#define tmrCOMMAND_START ((BaseType_t)1)
#define tmrCOMMAND_RESET ((BaseType_t)2)
#define tmrCOMMAND_STOP ((BaseType_t)3)
#define tmrCOMMAND_CHANGE_PERIOD ((BaseType_t)4)
#define tmrCOMMAND_DELETE ((BaseType_t)5)
#define tmrFIRST_FROM_ISR_COMMAND ((BaseType_t)6)
#define tmrCOMMAND_START_FROM_ISR ((BaseType_t)6)
#define tmrCOMMAND_RESET_FROM_ISR ((BaseType_t)7)
#define tmrCOMMAND_STOP_FROM_ISR ((BaseType_t)8)
#define tmrCOMMAND_CHANGE_PERIOD_FROM_ISR ((BaseType_t)9)

TimerHandle_t xTimerCreate(const char *name, TickType_t period, BaseType_t auto_reload, void *id,
                           TimerCallbackFunction_t callback);
TimerHandle_t xTimerCreateStatic(const char *name, TickType_t period, BaseType_t auto_reload, void *id,
                                 TimerCallbackFunction_t callback, StaticTimer_t *buffer);
BaseType_t xTimerGenericCommand(TimerHandle_t timer, BaseType_t command, TickType_t value, BaseType_t *woken,
                                TickType_t ticks_to_wait);
BaseType_t xTimerIsTimerActive(TimerHandle_t timer);
void *pvTimerGetTimerID(const TimerHandle_t timer);
void vTimerSetTimerID(TimerHandle_t timer, void *id);
const char *pcTimerGetName(TimerHandle_t timer);
TickType_t xTimerGetPeriod(TimerHandle_t timer);
TickType_t xTimerGetExpiryTime(TimerHandle_t timer);
void vTimerSetReloadMode(TimerHandle_t timer, BaseType_t auto_reload);
BaseType_t xTimerGetReloadMode(TimerHandle_t timer);
UBaseType_t uxTimerGetReloadMode(TimerHandle_t timer);
TaskHandle_t xTimerGetTimerDaemonTaskHandle(void);
BaseType_t xTimerGetStaticBuffer(TimerHandle_t timer, StaticTimer_t **buffer);
BaseType_t xTimerPendFunctionCall(PendedFunction_t function, void *param1, uint32_t param2, TickType_t ticks_to_wait);
BaseType_t xTimerPendFunctionCallFromISR(PendedFunction_t function, void *param1, uint32_t param2, BaseType_t *woken);

#define xTimerStart(t, w) xTimerGenericCommand((t), tmrCOMMAND_START, xTaskGetTickCount(), NULL, (w))
#define xTimerStop(t, w) xTimerGenericCommand((t), tmrCOMMAND_STOP, 0U, NULL, (w))
#define xTimerChangePeriod(t, p, w) xTimerGenericCommand((t), tmrCOMMAND_CHANGE_PERIOD, (p), NULL, (w))
#define xTimerDelete(t, w) xTimerGenericCommand((t), tmrCOMMAND_DELETE, 0U, NULL, (w))
#define xTimerReset(t, w) xTimerGenericCommand((t), tmrCOMMAND_RESET, xTaskGetTickCount(), NULL, (w))
#define xTimerStartFromISR(t, woken) \
    xTimerGenericCommand((t), tmrCOMMAND_START_FROM_ISR, xTaskGetTickCountFromISR(), (woken), 0U)
#define xTimerStopFromISR(t, woken) xTimerGenericCommand((t), tmrCOMMAND_STOP_FROM_ISR, 0, (woken), 0U)
#define xTimerChangePeriodFromISR(t, p, woken) \
    xTimerGenericCommand((t), tmrCOMMAND_CHANGE_PERIOD_FROM_ISR, (p), (woken), 0U)
#define xTimerResetFromISR(t, woken) \
    xTimerGenericCommand((t), tmrCOMMAND_RESET_FROM_ISR, xTaskGetTickCountFromISR(), (woken), 0U)

#ifdef __cplusplus
}
#endif
