/* rt_loop.c — the real-time loop around rt_node_cycle: SCHED_FIFO thread on
 * absolute CLOCK_MONOTONIC deadlines, mlockall, pre-faulted stack, optional
 * affinity; the record writer thread; stats snapshots (rt.h). */
#include <errno.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include "rt.h"

#define RT_STACK_BYTES (256u * 1024u)
#define RT_PREFAULT_BYTES (64u * 1024u)
/* The writer's stack: small, since mlockall(MCL_FUTURE) makes every page of
 * a new thread's stack resident (glibc's default would be 8 MB). */
#define RT_WRITER_STACK_BYTES (128u * 1024u)

static int64_t clock_ns(clockid_t c)
{
    struct timespec ts;
    clock_gettime(c, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static struct timespec to_ts(int64_t ns)
{
    struct timespec ts = {(time_t)(ns / 1000000000), (long)(ns % 1000000000)};
    return ts;
}

__attribute__((noinline)) static void prefault_stack(void)
{
    volatile unsigned char buf[RT_PREFAULT_BYTES];
    for (size_t i = 0; i < sizeof buf; i += 4096)
        buf[i] = 0;
    buf[sizeof buf - 1] = 0;
}

static void publish_snapshot(rt_node *n)
{
    if (atomic_load_explicit(&n->snapshot_req, memory_order_acquire) == 1) {
        *n->snapshot = n->stats;
        n->snapshot->record_written = atomic_load(&n->rec_written);
        atomic_store_explicit(&n->snapshot_req, 2, memory_order_release);
    }
}

static void *loop_main(void *p)
{
    rt_node *n = p;
    prefault_stack();
    int64_t period = n->period_ns;
    int64_t t0 = clock_ns(CLOCK_MONOTONIC) + period;
    rt_node_set_t0(n, t0);
    uint64_t max_ticks = n->cfg.duration_us ? n->cfg.duration_us * 1000u / (uint64_t)period : 0;
    int64_t deadline = t0;
    atomic_store(&n->running, true);
    atomic_store(&n->started, true);
    while (!atomic_load_explicit(&n->stop, memory_order_relaxed)) {
        struct timespec dl = to_ts(deadline);
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &dl, NULL) == EINTR) {
        }
        int64_t wake = clock_ns(CLOCK_MONOTONIC);
        int64_t wall = clock_ns(CLOCK_REALTIME);
        rt_node_cycle(n, n->tp, wake, wall);
        int64_t done = clock_ns(CLOCK_MONOTONIC);
        rt_node_account(n, wake - deadline, done - wake);
        publish_snapshot(n);
        if (max_ticks && (uint64_t)(n->k_last + 1) >= max_ticks)
            break;   /* wall time, whatever a bounded catch-up stepped */
        /* the next tick after the one just run; after a late cycle that is
         * the first tick after now, so no burst of catch-up cycles */
        deadline = n->t0_ns + (n->k_last + 1) * period;
    }
    int64_t req = atomic_load(&n->stop_req_ns);
    n->stop_to_end_ns = req ? clock_ns(CLOCK_MONOTONIC) - req : -1;
    atomic_store(&n->running, false);
    return NULL;
}

/* write(2) all of buf: whole lines reach the kernel, or an error is counted. */
static int write_all(int fd, const char *buf, size_t len)
{
    while (len > 0) {
        ssize_t w = write(fd, buf, len);
        if (w < 0) {
            if (errno == EINTR)
                continue;
            return -1;
        }
        buf += w;
        len -= (size_t)w;
    }
    return 0;
}

static void writer_flush(rt_node *n, int fd, size_t *used, uint64_t *lines)
{
    if (*used == 0)
        return;
    if (write_all(fd, n->rec_buf, *used) == 0)
        atomic_fetch_add(&n->rec_written, *lines);
    else
        atomic_fetch_add(&n->rec_errors, *lines);
    *used = 0;
    *lines = 0;
}

static void *writer_main(void *p)
{
    rt_node *n = p;
    canlog_frame lf;
    memset(&lf, 0, sizeof lf);
    snprintf(lf.ifname, sizeof lf.ifname, "%s", n->cfg.record_ifname ? n->cfg.record_ifname : "vcan0");
    int fd = fileno(n->cfg.record);
    fflush(n->cfg.record);   /* whatever the caller wrote before: ahead of our lines */
    const int64_t flush_ns = (int64_t)n->cfg.record_flush_ms * 1000000;
    size_t used = 0;
    uint64_t lines = 0;
    int64_t first_ns = 0;   /* when the oldest line in the buffer was formatted */
    for (;;) {
        uint64_t tail = atomic_load_explicit(&n->ring_tail, memory_order_relaxed);
        uint64_t head = atomic_load_explicit(&n->ring_head, memory_order_acquire);
        if (used > 0 && clock_ns(CLOCK_MONOTONIC) - first_ns >= flush_ns)
            writer_flush(n, fd, &used, &lines);
        if (tail == head) {
            if (!atomic_load(&n->running) && atomic_load(&n->stop)) {
                /* the loop has ended: one last look, then done */
                if (atomic_load_explicit(&n->ring_head, memory_order_acquire) == tail)
                    break;
                continue;
            }
            struct timespec d = {0, 2000000};
            nanosleep(&d, NULL);
            continue;
        }
        const rt_record_entry *e = &n->ring[tail & (RT_RECORD_RING - 1)];
        int64_t ts = e->ts_ns < 0 ? 0 : e->ts_ns;
        lf.ts_sec = (uint64_t)(ts / 1000000000);
        lf.ts_usec = (uint32_t)((ts % 1000000000) / 1000);
        lf.dir = e->dir;
        lf.fd = e->fd;
        lf.frame = e->frame;
        if (!e->fd) {
            lf.frame.flags = 0;
            if (lf.frame.len > CAN_MAX_DLEN)
                lf.frame.len = CAN_MAX_DLEN;
            if (lf.frame.can_id & CAN_RTR_FLAG)
                lf.frame.len = 0;
        }
        atomic_store_explicit(&n->ring_tail, tail + 1, memory_order_release);
        if (used + CANLOG_LINE_MAX > RT_RECORD_WBUF)
            writer_flush(n, fd, &used, &lines);
        int len = canlog_format(n->rec_buf + used, RT_RECORD_WBUF - used, &lf);
        if (len < 0) {
            atomic_fetch_add(&n->rec_errors, 1);
            continue;
        }
        if (used == 0)
            first_ns = clock_ns(CLOCK_MONOTONIC);
        used += (size_t)len;
        lines++;
    }
    writer_flush(n, fd, &used, &lines);
    return NULL;
}

int rt_start(rt_node *n, struct can_transport *t, char *err, size_t errlen)
{
    if (n->thread_started) {
        snprintf(err, errlen, "loop already started");
        return -1;
    }
    n->real_clock = true;
    atomic_store(&n->stop, false);
    atomic_store(&n->stop_req_ns, 0);
    n->stop_to_end_ns = -1;
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
        n->stats.mem_locked = true;
    } else {
        fprintf(stderr, "airbrake hil: warning: mlockall: %s (running with pageable memory)\n", strerror(errno));
    }
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setstacksize(&attr, RT_STACK_BYTES);
    cpu_set_t set;
    if (n->cfg.cpu >= 0) {
        CPU_ZERO(&set);
        CPU_SET(n->cfg.cpu, &set);
        if (pthread_attr_setaffinity_np(&attr, sizeof set, &set) == 0)
            n->stats.cpu_pinned = true;
    }
    n->tp = t;
    if (n->cfg.record != NULL) /* FD frames reach the record before the transport rejects them */
    {
        can_sock_set_fd_sink(&t->sock, rt_record_fd_frame, n);
        if (n->mon != NULL)
            can_sock_set_fd_sink(&n->mon->sock, rt_record_fd_frame, n);
    }
    atomic_store(&n->started, false);
    int rc = EPERM;
    if (n->cfg.prio > 0) {
        struct sched_param sp = {.sched_priority = n->cfg.prio};
        pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
        pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
        pthread_attr_setschedparam(&attr, &sp);
        rc = pthread_create(&n->thread, &attr, loop_main, n);
        if (rc == 0) {
            n->stats.sched_fifo = true;
        } else {
            fprintf(stderr, "airbrake hil: warning: SCHED_FIFO priority %d: %s (running with the normal policy)\n",
                    n->cfg.prio, strerror(rc));
        }
    }
    if (rc != 0) {
        pthread_attr_setinheritsched(&attr, PTHREAD_INHERIT_SCHED);
        rc = pthread_create(&n->thread, &attr, loop_main, n);
    }
    if (rc != 0 && n->stats.cpu_pinned) {
        fprintf(stderr, "airbrake hil: warning: CPU %d: %s (running unpinned)\n", n->cfg.cpu, strerror(rc));
        n->stats.cpu_pinned = false;
        pthread_attr_destroy(&attr);
        pthread_attr_init(&attr);
        pthread_attr_setstacksize(&attr, RT_STACK_BYTES);
        rc = pthread_create(&n->thread, &attr, loop_main, n);
    }
    pthread_attr_destroy(&attr);
    if (rc != 0) {
        snprintf(err, errlen, "pthread_create: %s", strerror(rc));
        return -1;
    }
    n->thread_started = true;
    if (n->cfg.record != NULL) {
        pthread_attr_t wa;
        pthread_attr_init(&wa);
        pthread_attr_setstacksize(&wa, RT_WRITER_STACK_BYTES);
        rc = pthread_create(&n->writer, &wa, writer_main, n);
        pthread_attr_destroy(&wa);
        if (rc != 0) {
            rt_stop(n);
            pthread_join(n->thread, NULL);
            n->thread_started = false;
            snprintf(err, errlen, "pthread_create (record writer): %s", strerror(rc));
            return -1;
        }
        n->writer_started = true;
    }
    /* the loop has set t0 and is running once `running` is set */
    while (!atomic_load(&n->started) && !atomic_load(&n->stop)) {
        struct timespec d = {0, 100000};
        nanosleep(&d, NULL);
    }
    return 0;
}

void rt_stop(rt_node *n)
{
    int64_t zero = 0;
    (void)atomic_compare_exchange_strong(&n->stop_req_ns, &zero, clock_ns(CLOCK_MONOTONIC));
    atomic_store(&n->stop, true);
}

static void rt_signal_set(sigset_t *set)
{
    sigemptyset(set);
    sigaddset(set, SIGINT);
    sigaddset(set, SIGTERM);
    sigaddset(set, SIGUSR1);
}

void rt_block_signals(void)
{
    sigset_t set;
    rt_signal_set(&set);
    pthread_sigmask(SIG_BLOCK, &set, NULL);
}

int rt_supervise(rt_node *n, FILE *report)
{
    sigset_t set;
    rt_signal_set(&set);
    rt_stats *s = n->snapshot2;
    int stopped_by = 0;
    while (rt_running(n)) {
        struct timespec to = {0, 20000000};
        int sig = sigtimedwait(&set, NULL, &to);
        if (sig == SIGUSR1) {
            rt_stats_snapshot(n, s);
            rt_stats_print(report, s, n->cfg.period_us);
            fflush(report);
        } else if (sig == SIGINT || sig == SIGTERM) {
            rt_stop(n);
            stopped_by = sig;
        }
    }
    return stopped_by;
}

bool rt_running(const rt_node *n)
{
    return atomic_load(&n->running);
}

void rt_join(rt_node *n)
{
    if (n->thread_started) {
        pthread_join(n->thread, NULL);
        n->thread_started = false;
    }
    atomic_store(&n->stop, true);
    if (n->writer_started) {
        pthread_join(n->writer, NULL);
        n->writer_started = false;
    }
    n->stats.record_written = atomic_load(&n->rec_written);
}

void rt_stats_snapshot(rt_node *n, rt_stats *out)
{
    if (n->thread_started && atomic_load(&n->running)) {
        atomic_store_explicit(&n->snapshot_req, 1, memory_order_release);
        for (int i = 0; i < 1000; i++) {
            if (atomic_load_explicit(&n->snapshot_req, memory_order_acquire) == 2) {
                *out = *n->snapshot;
                atomic_store(&n->snapshot_req, 0);
                return;
            }
            struct timespec d = {0, 100000};
            nanosleep(&d, NULL);
        }
        atomic_store(&n->snapshot_req, 0);
    }
    if (n->thread_started)
        rt_join(n);   /* the loop ended meanwhile: its stats are final */
    *out = n->stats;
    out->record_written = atomic_load(&n->rec_written);
}
