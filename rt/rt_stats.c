/* rt_stats.c — percentiles, text and JSON of the node's statistics. */
#include <inttypes.h>
#include <math.h>
#include <stdio.h>

#include "rt.h"

double rt_hist_quantile_us(const rt_hist *h, double q)
{
    if (h->n == 0)
        return 0.0;
    uint64_t need = (uint64_t)(q * (double)h->n + 0.999999);
    if (need < 1)
        need = 1;
    uint64_t c = 0;
    for (uint32_t i = 0; i <= RT_HIST_US; i++) {
        c += h->bin[i];
        if (c >= need)
            return (double)i;
    }
    return (double)RT_HIST_US;
}

static void hist_line(FILE *f, const char *name, const rt_hist *h)
{
    fprintf(f, "  %-22s n %" PRIu64 ", p50 %.0f, p99 %.0f, p99.9 %.0f, max %.1f, mean %.1f us\n", name, h->n,
            rt_hist_quantile_us(h, 0.5), rt_hist_quantile_us(h, 0.99), rt_hist_quantile_us(h, 0.999),
            (double)h->max_ns / 1e3, h->n ? h->sum_ns / (double)h->n / 1e3 : 0.0);
}

void rt_stats_print(FILE *f, const rt_stats *s, uint32_t period_us)
{
    fprintf(f, "airbrake hil: %" PRIu64 " cycles of %u us, %" PRIu64 " ticks of model time; SCHED_FIFO %s, memory %s, CPU %s\n",
            s->cycles, period_us, s->ticks, s->sched_fifo ? "yes" : "no", s->mem_locked ? "locked" : "not locked",
            s->cpu_pinned ? "pinned" : "any");
    fprintf(f,
            "  overruns %" PRIu64 " (missed ticks %" PRIu64 ", longest %" PRIu64 " us; model time caught up %" PRIu64
            " us, dropped %" PRIu64 " us; watchdog trips %" PRIu64 "; faults switched %" PRIu64
            "; fault commands accepted %" PRIu64 ", refused %" PRIu64 ", rejected %" PRIu64 ")\n",
            s->overruns, s->missed_ticks, s->late_max_us, s->caught_up_us, s->dropped_model_us, s->watchdog_trips,
            s->fault_switches, s->cmd_accepted, s->cmd_refused, s->cmd_rejected);
    hist_line(f, "wake-up latency", &s->latency);
    hist_line(f, "compute per cycle", &s->compute);
    hist_line(f, "pedal in -> frame out", &s->in_out);
    fprintf(f, "  frames in %" PRIu64 " (accepted %" PRIu64 ", unknown id %" PRIu64 ", ignored %" PRIu64 ", rtr %" PRIu64
               ", error frames %" PRIu64 ")\n",
            s->rx_frames, s->rx_accepted, s->rx_unknown_id, s->rx_ignored, s->rx_rtr, s->rx_err_frames);
    fprintf(f, "  decode errors: dlc %" PRIu64 ", range %" PRIu64 ", checksum %" PRIu64 ", counter %" PRIu64
               "; transport: dlc>8 %" PRIu64 ", fd %" PRIu64 ", bad size %" PRIu64 ", kernel drops %" PRIu64
               ", recv errors %" PRIu64 "\n",
            s->rx_dlc_errors, s->rx_range_errors, s->rx_checksum_errors, s->counter_errors, s->tp_dlc_rejected,
            s->tp_fd_rejected, s->tp_bad_size, s->tp_kernel_drops, s->rx_transport_errors);
    fprintf(f, "  counting socket (every other ID): %" PRIu64 " frames read, %" PRIu64 " kernel drops\n", s->mon_frames,
            s->mon_kernel_drops);
    fprintf(f, "  input monitor: counter repeated %" PRIu64 ", stuck %" PRIu64 ", skipped %" PRIu64 ", rate %" PRIu64
               ", impostor frames %" PRIu64 ", sources disqualified %" PRIu64 " times%s\n",
            s->rx_counter_repeated, s->rx_counter_stuck, s->rx_counter_skipped, s->rx_rate_errors, s->rx_impostor,
            s->input_invalid_episodes, s->rx_impostor ? " (ANOTHER SENDER ON OUR OUTPUT IDS)" : "");
    fprintf(f, "  frames out %" PRIu64 " (busy %" PRIu64 ", send errors %" PRIu64 ", saturated %" PRIu64 ")\n",
            s->tx_frames, s->tx_busy, s->tx_errors, s->tx_saturated);
    fprintf(f,
            "  send on change: %" PRIu64 " frames between cycles, %" PRIu64
            " cycles a change waited (bucket empty or gap)\n",
            s->tx_on_change, s->tx_on_change_held);
    fprintf(f, "  input: %s, %" PRIu64 " timeouts; model %s\n",
            s->input_timeout ? "TIMED OUT (fail-safe)" : "ok", s->input_timeouts, s->model_fault ? "FAULT" : "ok");
    if (s->record_pushed)
        fprintf(f, "  record: %" PRIu64 " frames passed, %" PRIu64 " written, %" PRIu64 " dropped\n", s->record_pushed,
                s->record_written, s->record_dropped);
}

/* A JSON number, or null for NaN/Inf (JSON has neither). */
static void json_num(FILE *f, const char *key, double v, int decimals, const char *sep)
{
    if (isfinite(v))
        fprintf(f, "\"%s\": %.*f%s", key, decimals, v, sep);
    else
        fprintf(f, "\"%s\": null%s", key, sep);
}

static void hist_json(FILE *f, const char *name, const rt_hist *h, int last)
{
    fprintf(f, "  \"%s\": {\"n\": %" PRIu64 ", ", name, h->n);
    json_num(f, "p50_us", rt_hist_quantile_us(h, 0.5), 0, ", ");
    json_num(f, "p99_us", rt_hist_quantile_us(h, 0.99), 0, ", ");
    json_num(f, "p999_us", rt_hist_quantile_us(h, 0.999), 0, ", ");
    json_num(f, "max_us", (double)h->max_ns / 1e3, 3, ", ");
    json_num(f, "mean_us", h->n ? h->sum_ns / (double)h->n / 1e3 : 0.0, 3, "");
    fprintf(f, "}%s\n", last ? "" : ",");
}

int rt_stats_json(FILE *f, const rt_stats *s, uint32_t period_us)
{
    fprintf(f, "{\n  \"period_us\": %u,\n  \"cycles\": %" PRIu64 ",\n  \"ticks\": %" PRIu64 ",\n", period_us, s->cycles, s->ticks);
    fprintf(f, "  \"sched_fifo\": %s,\n  \"mem_locked\": %s,\n  \"cpu_pinned\": %s,\n", s->sched_fifo ? "true" : "false",
            s->mem_locked ? "true" : "false", s->cpu_pinned ? "true" : "false");
    fprintf(f, "  \"overruns\": %" PRIu64 ",\n  \"missed_ticks\": %" PRIu64 ",\n  \"dropped_model_us\": %" PRIu64 ",\n",
            s->overruns, s->missed_ticks, s->dropped_model_us);
    fprintf(f, "  \"caught_up_us\": %" PRIu64 ",\n  \"late_max_us\": %" PRIu64 ",\n  \"watchdog_trips\": %" PRIu64 ",\n",
            s->caught_up_us, s->late_max_us, s->watchdog_trips);
    fprintf(f, "  \"fault_switches\": %" PRIu64 ",\n", s->fault_switches);
    fprintf(f, "  \"cmd_accepted\": %" PRIu64 ",\n  \"cmd_refused\": %" PRIu64 ",\n  \"cmd_rejected\": %" PRIu64 ",\n",
            s->cmd_accepted, s->cmd_refused, s->cmd_rejected);
    fprintf(f, "  \"monitor_frames\": %" PRIu64 ",\n  \"monitor_kernel_drops\": %" PRIu64 ",\n", s->mon_frames,
            s->mon_kernel_drops);
    const struct { const char *k; uint64_t v; } c[] = {
        {"rx_frames", s->rx_frames}, {"rx_accepted", s->rx_accepted}, {"rx_unknown_id", s->rx_unknown_id},
        {"rx_ignored", s->rx_ignored}, {"rx_rtr", s->rx_rtr}, {"rx_err_frames", s->rx_err_frames},
        {"rx_dlc_errors", s->rx_dlc_errors}, {"rx_range_errors", s->rx_range_errors},
        {"rx_checksum_errors", s->rx_checksum_errors}, {"counter_errors", s->counter_errors},
        {"rx_counter_repeated", s->rx_counter_repeated}, {"rx_counter_stuck", s->rx_counter_stuck},
        {"rx_counter_skipped", s->rx_counter_skipped}, {"rx_rate_errors", s->rx_rate_errors},
        {"rx_impostor", s->rx_impostor}, {"input_invalid_episodes", s->input_invalid_episodes},
        {"rx_transport_errors", s->rx_transport_errors}, {"transport_dlc_rejected", s->tp_dlc_rejected},
        {"transport_fd_rejected", s->tp_fd_rejected}, {"transport_bad_size", s->tp_bad_size},
        {"transport_kernel_drops", s->tp_kernel_drops}, {"input_timeouts", s->input_timeouts},
        {"tx_frames", s->tx_frames}, {"tx_busy", s->tx_busy}, {"tx_errors", s->tx_errors},
        {"tx_saturated", s->tx_saturated}, {"record_pushed", s->record_pushed},
        {"record_written", s->record_written}, {"record_dropped", s->record_dropped},
    };
    for (size_t i = 0; i < sizeof c / sizeof c[0]; i++)
        fprintf(f, "  \"%s\": %" PRIu64 ",\n", c[i].k, c[i].v);
    fprintf(f, "  \"tx_on_change\": %" PRIu64 ",\n  \"tx_on_change_held\": %" PRIu64 ",\n", s->tx_on_change,
            s->tx_on_change_held);
    fprintf(f, "  \"input_timeout\": %s,\n  \"input_invalid\": %s,\n  \"failsafe\": %s,\n  \"model_fault\": %s,\n",
            s->input_timeout ? "true" : "false", s->input_invalid ? "true" : "false", s->failsafe ? "true" : "false",
            s->model_fault ? "true" : "false");
    hist_json(f, "latency", &s->latency, 0);
    hist_json(f, "compute", &s->compute, 0);
    hist_json(f, "input_to_output", &s->in_out, 1);
    fprintf(f, "}\n");
    return ferror(f) ? -1 : 0;
}
