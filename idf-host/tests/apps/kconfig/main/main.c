/* Prints the values its Kconfig.projbuild declares and a few ESP-IDF defaults. */
#include <stdio.h>
#include "sdkconfig.h"

void app_main(void) {
    printf("agent=%d\n", CONFIG_ROBOT_AGENT_ID);
    printf("ssid=%s\n", CONFIG_ROBOT_SSID);
#ifdef CONFIG_ROBOT_TELEMETRY
    printf("telemetry=y port=%d\n", CONFIG_ROBOT_TELEMETRY_PORT);
#else
    printf("telemetry=n\n");
#endif
#if defined(CONFIG_ROBOT_CONTROLLER_PID) && !defined(CONFIG_ROBOT_CONTROLLER_LQR)
    printf("controller=pid\n");
#elif defined(CONFIG_ROBOT_CONTROLLER_LQR) && !defined(CONFIG_ROBOT_CONTROLLER_PID)
    printf("controller=lqr\n");
#else
    printf("controller=?\n");
#endif
    printf("mask=0x%x\n", CONFIG_ROBOT_MASK);
    printf("idf: hz=%d log=%d main_stack=%d wifi_rx=%d sockets=%d mss=%d target=%s\n", CONFIG_FREERTOS_HZ,
           CONFIG_LOG_DEFAULT_LEVEL, CONFIG_ESP_MAIN_TASK_STACK_SIZE, CONFIG_ESP_WIFI_STATIC_RX_BUFFER_NUM,
           CONFIG_LWIP_MAX_SOCKETS, CONFIG_LWIP_TCP_MSS, CONFIG_IDF_TARGET);
#ifdef CONFIG_EXAMPLE_WIFI_SSID
    printf("protocol_examples_common's options are there, unasked\n");
#endif
#ifdef CONFIG_LAB_EXTRA
    printf("extra=%d\n", CONFIG_LAB_EXTRA);
#endif
}
