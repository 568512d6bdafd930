/* The process entry point of a host-built app, above every layer of the runtime: start-up, the
 * crash report, SIGTERM and SIGINT handling; the drivers' registrations with the port, then, when
 * the rig asks for a fork server (HIL_FORK_SERVER_FD), serving forks, each child going on from
 * there as a run of its own (fork_server.c); the virtual clock's channel when the rig gives one,
 * the scheduler (the tasks on one thread on the virtual clock, a thread each on the real clock or
 * under a debugger), then app_main in the "main" task
 * (priority 1) like ESP-IDF, logging "main_task: Started on CPU0" and "Calling app_main()" before
 * it and "Returned from app_main()" when it returns (5.1+). */
#define _GNU_SOURCE
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include "esp_idf_version.h"
#include "esp_log.h"
#include "hil_drivers.h"
#include "hil_fork_server.h"
#include "hil_vlink.h"
#include "vnet.h"

void app_main(void);

static void write_str(const char *s) {
    ssize_t r = write(2, s, strlen(s));
    (void)r;
}

/* Like the chip's panic handler: say what happened and in which task, then die of the signal. */
static void on_crash(int sig) {
    char num[12];
    int n = sig, i = (int)sizeof num - 1;
    num[i] = '\0';
    do {
        num[--i] = (char)('0' + n % 10);
        n /= 10;
    } while (n > 0 && i > 0);
    write_str("\nGuru Meditation Error: host signal ");
    write_str(num + i);
    write_str(" (");
    write_str(sigabbrev_np(sig) ? sigabbrev_np(sig) : "?");
    write_str(") in task \"");
    write_str(hil_current_task_name());
    write_str("\"\n");
    signal(sig, SIG_DFL);
    raise(sig);
}

static void install_crash_handlers(void) {
    static const int signals[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT};
    for (size_t i = 0; i < sizeof signals / sizeof signals[0]; i++) {
        struct sigaction sa;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_crash;
        sa.sa_flags = SA_RESETHAND | SA_NODEFER;
        sigaction(signals[i], &sa, NULL);
    }
    signal(SIGPIPE, SIG_IGN);
}

static sigset_t stop_signals;
static pid_t parent;

/* Ends the app on SIGTERM/SIGINT, and when the process that started it is gone (an orphaned
 * firmware must not hold the rig's pty and ports). */
static void *stop_watcher(void *arg) {
    (void)arg;
    const struct timespec period = {.tv_sec = 0, .tv_nsec = 500 * 1000000L};
    for (;;) {
        if (sigtimedwait(&stop_signals, NULL, &period) > 0) break;
        if (getppid() != parent) {
            fprintf(stderr, "hil: the parent process is gone; stopping\n");
            break;
        }
    }
    fflush(stdout);
    _exit(0);
}

/* HIL_GDB_WAIT=1: hold start-up until a debugger is attached (TracerPid in /proc/self/status,
 * polled every 20 ms; an interactive gdb stays attached, so the app then runs under it). Returns
 * whether it was asked to. */
static bool wait_for_debugger(void) {
    const char *wait = getenv("HIL_GDB_WAIT");
    if (!wait || !*wait || strcmp(wait, "0") == 0) return false;
    fprintf(stderr, "hil: pid %d waits for gdb: gdb -p %d\n", (int)getpid(), (int)getpid());
    for (;;) {
        FILE *status = fopen("/proc/self/status", "r");
        char line[128];
        int tracer = 0;
        while (status && fgets(line, sizeof line, status))
            if (sscanf(line, "TracerPid: %d", &tracer) == 1) break;
        if (status) fclose(status);
        if (tracer != 0) return true;
        struct timespec pause = {.tv_sec = 0, .tv_nsec = 20 * 1000000L};
        nanosleep(&pause, NULL);
    }
}

int main(void) {
    /* what does not depend on the run: done once by a fork server */
    setvbuf(stdout, NULL, _IOLBF, 0);
    install_crash_handlers();
    hil_uart_init();
    hil_vnet_init();
    int server = hil_fork_server_fd_from_env();
    if (server >= 0) hil_fork_serve(server); /* returns in each run's child */
    parent = getppid();
    /* Start like the chip, with nothing open but the console (and the rig's control channel on the
     * virtual clock): descriptors a launcher leaked (its pty master, sockets) would otherwise keep
     * the rig's ends alive. */
    int control = hil_vlink_fd_from_env();
    if (control > 3) close_range(3, (unsigned)control - 1, 0);
    closefrom(control >= 3 ? control + 1 : 3);
    bool debugged = wait_for_debugger();
    sigemptyset(&stop_signals);
    sigaddset(&stop_signals, SIGTERM);
    sigaddset(&stop_signals, SIGINT);
    pthread_sigmask(SIG_BLOCK, &stop_signals, NULL);
    pthread_t watcher;
    if (pthread_create(&watcher, NULL, stop_watcher, NULL) != 0) {
        fprintf(stderr, "hil: cannot start the signal thread\n");
        return 2;
    }
    if (control >= 0) hil_vlink_init(control);
    /* on the virtual clock the tasks share the main thread, unless a debugger is to see each task
     * as a thread of its own */
    hil_sched_init(control >= 0 && !debugged);
    if (!hil_net_init()) return 2;
#if ESP_IDF_VERSION >= ESP_IDF_VERSION_VAL(5, 1, 0)
    /* ESP-IDF 5.1+'s main_task (components/freertos/app_startup.c), whose lines pytest files
     * wait for */
    ESP_LOGI("main_task", "Started on CPU0");
#endif
    hil_task_wdt_startup();
#if ESP_IDF_VERSION >= ESP_IDF_VERSION_VAL(5, 1, 0)
    ESP_LOGI("main_task", "Calling app_main()");
#endif
    app_main();
#if ESP_IDF_VERSION >= ESP_IDF_VERSION_VAL(5, 1, 0)
    ESP_LOGI("main_task", "Returned from app_main()");
#endif
    hil_main_task_done();
}
