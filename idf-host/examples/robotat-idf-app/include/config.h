/* Lab facts and tuning of the Robotat 3pi+ firmware: addresses, ports, task periods, robot
 * geometry, controller gains and EKF noise (the field values). */
#pragma once

#define WIFI_SSID "Robotat"
#define WIFI_PASS "iemtbmcit116"
#define ROBOT_IP "192.168.50.100"
#define ROBOT_GW "192.168.50.1"
#define ROBOT_NETMASK "255.255.255.0"

#define ROBOTAT_SERVER_IP "192.168.50.200"
#define ROBOTAT_SERVER_PORT 1883
/* The Robotat rigid body this robot carries: 125 as in the field; a fleet's scenario gives each
 * robot its own (`[robots.sdkconfig] CONFIG_ROBOTAT_AGENT_ID = 2`). */
#ifdef CONFIG_ROBOTAT_AGENT_ID
#define AGENT_ID CONFIG_ROBOTAT_AGENT_ID
#else
#define AGENT_ID 125
#endif
#define MARKER_YAW_OFFSET 3.2 /* rad: marker body yaw minus robot heading */
#define ROBOTAT_TIMEOUT_MS 1000

#define WAYPOINT_PORT 5005
#define MONITOR_IP "192.168.50.116"
#define MONITOR_PORT 8888

#define ROBOT_UART UART_NUM_2
#define ROBOT_UART_TX GPIO_NUM_17
#define ROBOT_UART_RX GPIO_NUM_16
#define ROBOT_UART_BAUD 115200
#define ODOMETRY_READ_MAX 199

#define PERIOD_MS 100
/* From an odometry report to the wheels turning at the command it led to: the wait for the next
 * uart_tx tick plus the 32U4's own speed loop. The controller steers from the pose projected
 * this far ahead. */
#ifndef COMMAND_LATENCY_S
#define COMMAND_LATENCY_S 0.15
#endif

/* Pololu 3pi+ 32U4: wheel radius and half the wheel separation, metres. */
#define WHEEL_RADIUS 0.016
#define HALF_WHEEL_BASE 0.0395
#define MAX_RPM 850.0

/* Exponential-approach PID, field gains. */
#define VMAX 0.7
#define ALPHA 50.0
#define KP_O 2.0
#define KI_O 0.0001
#define KD_O (-1.0)
#define GOAL_RADIUS 0.1
/* A queued waypoint this close is passed for the next one. */
#ifndef WAYPOINT_REACHED
#define WAYPOINT_REACHED 0.2
#endif

/* EKF noise, field values. */
#define SIGMA_DRHO 0.0189375770
#define SIGMA_DTHETA 0.0000105891
#define SIGMA_X 0.0000000098
#define SIGMA_Y 0.0000000026
#define SIGMA_THETA 0.0162853
