/* Robotat 3pi+ firmware for the ESP32: drives a Pololu 3pi+ along waypoints, fusing the 32U4's
 * odometry with the Robotat motion-capture pose in an EKF.
 *
 *   uart_tx     20  every 100 ms: CBOR [phiL, phiR] (float32 rpm) to the 32U4 on UART2
 *   uart_rx     19  odometry JSON from the 32U4: EKF predict, controller
 *   robotat     18  after each odometry report (at most 100 ms apart): pose of agent 125, EKF correct
 *   tcp_receive 17  waypoint server on TCP 5005: 8-byte (xg, yg) little-endian float pairs, queued
 *   udp_send    16  every 100 ms: telemetry JSON to the monitor PC
 */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "cJSON.h"
#include "cbor.h"
#include "config.h"
#include "controller.h"
#include "waypoints.h"
#include "driver/gpio.h"
#include "driver/uart.h"
#include "ekf.h"
#include "esp_log.h"
#include "esp_system.h"
#include "ezwifi.h"
#include "freertos/FreeRTOS.h"
#include "freertos/semphr.h"
#include "freertos/task.h"
#include "lwip/err.h"
#include "lwip/sockets.h"
#include "lwip/sys.h"

static const char *TAG = "robotat-app";

/* Shared by the tasks, under `state_lock`. */
static SemaphoreHandle_t state_lock;
static ekf_t ekf;
static bool have_pose; /* the robot holds still until the first mocap pose... */
static controller_t controller;
static float phi_left, phi_right;
static waypoints_t waypoints; /* ...and until the first waypoint */
static TaskHandle_t robotat_handle; /* woken by uart_rx after each odometry report */

/* ---- UART link to the 32U4 ---- */

static void uart_init(void) {
    const uart_config_t uart_config = {
        .baud_rate = ROBOT_UART_BAUD,
        .data_bits = UART_DATA_8_BITS,
        .parity = UART_PARITY_DISABLE,
        .stop_bits = UART_STOP_BITS_1,
        .flow_ctrl = UART_HW_FLOWCTRL_DISABLE,
        .source_clk = UART_SCLK_APB,
    };
    ESP_ERROR_CHECK(uart_driver_install(ROBOT_UART, 1024 * 2, 0, 0, NULL, 0));
    ESP_ERROR_CHECK(uart_param_config(ROBOT_UART, &uart_config));
    ESP_ERROR_CHECK(uart_set_pin(ROBOT_UART, ROBOT_UART_TX, ROBOT_UART_RX, UART_PIN_NO_CHANGE, UART_PIN_NO_CHANGE));
}

static void uart_tx_task(void *arg) {
    (void)arg;
    uint8_t buf[32];
    TickType_t last_wake = xTaskGetTickCount();
    for (;;) {
        xSemaphoreTake(state_lock, portMAX_DELAY);
        float left = phi_left, right = phi_right;
        xSemaphoreGive(state_lock);
        CborEncoder encoder, array;
        cbor_encoder_init(&encoder, buf, sizeof buf, 0);
        cbor_encoder_create_array(&encoder, &array, 2);
        cbor_encode_float(&array, left);
        cbor_encode_float(&array, right);
        cbor_encoder_close_container(&encoder, &array);
        uart_write_bytes(ROBOT_UART, buf, cbor_encoder_get_buffer_size(&encoder, buf));
        vTaskDelayUntil(&last_wake, pdMS_TO_TICKS(PERIOD_MS));
    }
}

/* The pose `dt` seconds ahead if the wheels keep turning at (left, right) rpm. */
static void predict_pose(const ekf_t *e, float left, float right, double dt, double *x, double *y, double *theta) {
    double to_rad_s = 2.0 * M_PI / 60.0;
    double v = WHEEL_RADIUS * (left + right) * to_rad_s / 2.0;
    double w = WHEEL_RADIUS * (right - left) * to_rad_s / (2.0 * HALF_WHEEL_BASE);
    double mid = e->theta + w * dt / 2.0;
    *x = e->x + v * dt * cos(mid);
    *y = e->y + v * dt * sin(mid);
    *theta = wrap_angle(e->theta + w * dt);
}

static bool read_number(const cJSON *report, const char *key, double *value) {
    const cJSON *item = cJSON_GetObjectItem(report, key);
    if (!cJSON_IsNumber(item)) return false;
    *value = item->valuedouble;
    return true;
}

static void uart_rx_task(void *arg) {
    (void)arg;
    char data[ODOMETRY_READ_MAX + 1];
    for (;;) {
        int len = uart_read_bytes(ROBOT_UART, data, ODOMETRY_READ_MAX, pdMS_TO_TICKS(PERIOD_MS));
        if (len <= 0) continue;
        data[len] = '\0';
        const char *start = strchr(data, '{');
        if (!start) continue;
        cJSON *report = cJSON_ParseWithOpts(start, NULL, 0);
        double drho, dtheta;
        bool ok = report && read_number(report, "drho", &drho) && read_number(report, "dtheta", &dtheta);
        cJSON_Delete(report);
        if (!ok) {
            ESP_LOGW(TAG, "odometry: unusable report (%d bytes)", len);
            continue;
        }
        xSemaphoreTake(state_lock, portMAX_DELAY);
        ekf_predict(&ekf, drho, dtheta);
        double goal_x, goal_y, x, y, theta;
        /* the command goes out at the next uart_tx tick: steer from where the robot will be then */
        predict_pose(&ekf, phi_left, phi_right, COMMAND_LATENCY_S, &x, &y, &theta);
        if (have_pose && waypoints_goal(&waypoints, x, y, theta, &goal_x, &goal_y)) {
            controller_step(&controller, x, y, theta, goal_x, goal_y, &phi_left, &phi_right);
        } else {
            phi_left = phi_right = 0.0f;
        }
        xSemaphoreGive(state_lock);
        if (robotat_handle) xTaskNotifyGive(robotat_handle);
    }
}

/* ---- Robotat client ---- */

static int robotat_connect(void) {
    struct sockaddr_in server = {0};
    server.sin_family = AF_INET;
    server.sin_port = htons(ROBOTAT_SERVER_PORT);
    server.sin_addr.s_addr = inet_addr(ROBOTAT_SERVER_IP);
    int sock = socket(AF_INET, SOCK_STREAM, IPPROTO_IP);
    if (sock < 0) return -1;
    if (connect(sock, (struct sockaddr *)&server, sizeof server) != 0) {
        ESP_LOGE(TAG, "robotat: connect to %s:%d failed: errno %d", ROBOTAT_SERVER_IP, ROBOTAT_SERVER_PORT, errno);
        close(sock);
        return -1;
    }
    ESP_LOGI(TAG, "robotat: connected to %s:%d", ROBOTAT_SERVER_IP, ROBOTAT_SERVER_PORT);
    return sock;
}

/* The 7 numbers of the first body in the reply: `{"data":[x,y,z,qw,qx,qy,qz]}` (or a bare array). */
static bool parse_pose(const char *reply, double pose[7]) {
    cJSON *root = cJSON_Parse(reply);
    const cJSON *data = cJSON_IsObject(root) ? cJSON_GetObjectItem(root, "data") : root;
    bool ok = cJSON_IsArray(data) && cJSON_GetArraySize(data) >= 7;
    for (int i = 0; ok && i < 7; i++) {
        const cJSON *item = cJSON_GetArrayItem(data, i);
        ok = cJSON_IsNumber(item);
        if (ok) pose[i] = item->valuedouble;
    }
    cJSON_Delete(root);
    return ok;
}

/* Discards whatever is already waiting on the socket (the server's greeting on connect, a late
 * reply to an earlier request), as the lab's MATLAB toolbox flushes before every request: the
 * next recv then reads the reply to the request just sent. False when the connection is gone. */
static bool robotat_drain(int sock) {
    char stale[256];
    for (;;) {
        int len = recv(sock, stale, sizeof stale, MSG_DONTWAIT);
        if (len > 0) continue;
        if (len == 0) return false;
        return errno == EWOULDBLOCK || errno == EAGAIN;
    }
}

static void robotat_task(void *arg) {
    int sock = *(int *)arg; /* app_main's local: read before xTaskCreate returns */
    char request[64];
    int request_len = snprintf(request, sizeof request, "{\"dst\":1,\"cmd\":1,\"pld\":%d}", AGENT_ID);
    char reply[256];
    double previous[7] = {0};
    for (;;) {
        /* Right after each odometry report (or every 100 ms without one): the pose then comes
         * from the start of the next report's interval, so predict never counts motion twice. */
        ulTaskNotifyTake(pdTRUE, pdMS_TO_TICKS(PERIOD_MS));
        if (!robotat_drain(sock)) {
            ESP_LOGE(TAG, "robotat: connection lost");
            break;
        }
        if (send(sock, request, request_len, 0) != request_len) {
            ESP_LOGE(TAG, "robotat: send failed: errno %d", errno);
            continue;
        }
        fd_set readable;
        FD_ZERO(&readable);
        FD_SET(sock, &readable);
        struct timeval timeout = {.tv_sec = ROBOTAT_TIMEOUT_MS / 1000, .tv_usec = (ROBOTAT_TIMEOUT_MS % 1000) * 1000};
        if (select(sock + 1, &readable, NULL, NULL, &timeout) <= 0) {
            ESP_LOGW(TAG, "robotat: no reply within %d ms", ROBOTAT_TIMEOUT_MS);
            continue;
        }
        int len = recv(sock, reply, sizeof reply - 1, 0);
        if (len <= 0) {
            ESP_LOGE(TAG, "robotat: connection lost");
            break;
        }
        reply[len] = '\0';
        double pose[7];
        if (!parse_pose(reply, pose)) {
            ESP_LOGW(TAG, "robotat: malformed reply");
            continue;
        }
        bool zeros = true, frozen = true;
        for (int i = 0; i < 7; i++) {
            zeros = zeros && pose[i] == 0.0;
            frozen = frozen && pose[i] == previous[i];
        }
        memcpy(previous, pose, sizeof previous);
        if (zeros || frozen) continue; /* untracked body: keep dead-reckoning */
        double qw = pose[3], qx = pose[4], qy = pose[5], qz = pose[6];
        double yaw = atan2(qz - qx, qw - qy) + atan2(qx + qz, qy + qw);
        xSemaphoreTake(state_lock, portMAX_DELAY);
        ekf_correct(&ekf, pose[0], pose[1], wrap_angle(yaw - MARKER_YAW_OFFSET));
        have_pose = true;
        xSemaphoreGive(state_lock);
    }
    close(sock);
    vTaskDelete(NULL);
}

/* ---- waypoint server ---- */

static void tcp_receive_task(void *arg) {
    (void)arg;
    int listener = socket(AF_INET, SOCK_STREAM, IPPROTO_IP);
    int reuse = 1;
    setsockopt(listener, SOL_SOCKET, SO_REUSEADDR, &reuse, sizeof reuse);
    struct sockaddr_in addr = {0};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(WAYPOINT_PORT);
    addr.sin_addr.s_addr = htonl(INADDR_ANY);
    if (bind(listener, (struct sockaddr *)&addr, sizeof addr) != 0 || listen(listener, 1) != 0) {
        ESP_LOGE(TAG, "waypoints: cannot listen on port %d: errno %d", WAYPOINT_PORT, errno);
        vTaskDelete(NULL);
    }
    ESP_LOGI(TAG, "waypoints: listening on port %d", WAYPOINT_PORT);
    uint8_t buf[8 * 16];
    for (;;) {
        int client = accept(listener, NULL, NULL);
        if (client < 0) continue;
        ESP_LOGI(TAG, "waypoints: client connected");
        for (;;) {
            int len = recv(client, buf, sizeof buf, 0);
            if (len <= 0) break;
            if (len % 8 == 0) { /* (xg, yg) pairs, queued in order */
                xSemaphoreTake(state_lock, portMAX_DELAY);
                for (int i = 0; i < len; i += 8) {
                    float xy[2];
                    memcpy(xy, buf + i, sizeof xy);
                    if (!waypoints_push(&waypoints, xy[0], xy[1])) ESP_LOGW(TAG, "waypoints: queue full");
                }
                xSemaphoreGive(state_lock);
            } else {
                ESP_LOGW(TAG, "waypoints: dropped %d bytes (not whole pairs)", len);
            }
            vTaskDelay(pdMS_TO_TICKS(PERIOD_MS));
        }
        ESP_LOGI(TAG, "waypoints: client left");
        close(client);
    }
}

/* ---- telemetry ---- */

static void udp_send_task(void *arg) {
    (void)arg;
    int sock = socket(AF_INET, SOCK_DGRAM, IPPROTO_IP);
    struct sockaddr_in monitor = {0};
    monitor.sin_family = AF_INET;
    monitor.sin_port = htons(MONITOR_PORT);
    monitor.sin_addr.s_addr = inet_addr(MONITOR_IP);
    char msg[160];
    TickType_t last_wake = xTaskGetTickCount();
    for (;;) {
        xSemaphoreTake(state_lock, portMAX_DELAY);
        double goal_x = 0, goal_y = 0;
        waypoints_current(&waypoints, &goal_x, &goal_y);
        int len = snprintf(msg, sizeof msg, "{\"x\":%.4f,\"y\":%.4f,\"thetaK\":%.4f,\"xg\":%.4f,\"yg\":%.4f}", ekf.x,
                           ekf.y, ekf.theta, goal_x, goal_y);
        xSemaphoreGive(state_lock);
        sendto(sock, msg, len, 0, (struct sockaddr *)&monitor, sizeof monitor);
        vTaskDelayUntil(&last_wake, pdMS_TO_TICKS(PERIOD_MS));
    }
}

void app_main(void) {
    state_lock = xSemaphoreCreateMutex();
    ekf_init(&ekf);
    if (ezwifi_connect_static(WIFI_SSID, WIFI_PASS, ROBOT_IP, ROBOT_GW, ROBOT_NETMASK) != ESP_OK) {
        esp_restart();
    }
    vTaskDelay(pdMS_TO_TICKS(2000));
    int sock = robotat_connect();
    if (sock < 0) {
        ESP_LOGE(TAG, "no Robotat server: stopping");
        return;
    }
    uart_init();
    xTaskCreate(uart_tx_task, "uart_tx", 4096, NULL, 20, NULL);
    xTaskCreate(uart_rx_task, "uart_rx", 8192, NULL, 19, NULL);
    xTaskCreate(robotat_task, "robotat", 8192, &sock, 18, &robotat_handle);
    xTaskCreate(tcp_receive_task, "tcp_receive", 4096, NULL, 17, NULL);
    xTaskCreate(udp_send_task, "udp_send", 4096, NULL, 16, NULL);
    ESP_LOGI(TAG, "running");
}
