/* Signal codec: physical <-> raw <-> bits. No allocation, no system calls,
 * at most 64 bit steps per signal (see dbc.h). */
#include "dbc.h"

#include <float.h>
#include <math.h>
#include <string.h>

static uint64_t mask_bits(unsigned n) { return n >= 64u ? UINT64_MAX : ((uint64_t)1 << n) - 1u; }

/* Position (DBC numbering) of the next less significant bit in Motorola order. */
static unsigned moto_next(unsigned pos) { return (pos % 8u == 0u) ? pos + 15u : pos - 1u; }

static bool sig_ok(const dbc_signal *s)
{
    return s && s->length_bits >= 1u && s->length_bits <= 64u && s->bytes_needed >= 1u &&
           s->bytes_needed <= DBC_MAX_FRAME_BYTES;
}

dbc_status dbc_raw_insert(const dbc_signal *sig, uint64_t raw_bits, uint8_t *data, size_t len_bytes)
{
    if (!sig_ok(sig) || !data) {
        return DBC_EINVAL;
    }
    if (len_bytes < sig->bytes_needed) {
        return DBC_NOT_PRESENT;
    }
    const unsigned n = sig->length_bits;
    if (sig->byte_order == DBC_INTEL) {
        unsigned pos = sig->start_bit;
        for (unsigned i = 0; i < n; i++, pos++) { /* value bit i, LSB first */
            uint8_t m = (uint8_t)(1u << (pos % 8u));
            if ((raw_bits >> i) & 1u) {
                data[pos / 8u] |= m;
            } else {
                data[pos / 8u] &= (uint8_t)~m;
            }
        }
    } else {
        unsigned pos = sig->start_bit;
        for (unsigned i = n; i-- > 0;) { /* value bit i, MSB first */
            uint8_t m = (uint8_t)(1u << (pos % 8u));
            if ((raw_bits >> i) & 1u) {
                data[pos / 8u] |= m;
            } else {
                data[pos / 8u] &= (uint8_t)~m;
            }
            if (i > 0) {
                pos = moto_next(pos);
            }
        }
    }
    return DBC_OK;
}

dbc_status dbc_raw_extract(const dbc_signal *sig, const uint8_t *data, size_t len_bytes, uint64_t *raw_bits)
{
    if (!sig_ok(sig) || (!data && len_bytes > 0) || !raw_bits) {
        return DBC_EINVAL;
    }
    if (len_bytes < sig->bytes_needed) {
        return DBC_NOT_PRESENT;
    }
    const unsigned n = sig->length_bits;
    uint64_t v = 0;
    unsigned pos = sig->start_bit;
    if (sig->byte_order == DBC_INTEL) {
        for (unsigned i = 0; i < n; i++, pos++) {
            v |= (uint64_t)((data[pos / 8u] >> (pos % 8u)) & 1u) << i;
        }
    } else {
        for (unsigned i = n; i-- > 0;) {
            v |= (uint64_t)((data[pos / 8u] >> (pos % 8u)) & 1u) << i;
            if (i > 0) {
                pos = moto_next(pos);
            }
        }
    }
    *raw_bits = v;
    return DBC_OK;
}

int64_t dbc_signal_raw_as_int(const dbc_signal *sig, uint64_t raw_bits)
{
    if (!sig_ok(sig)) {
        return 0;
    }
    const unsigned n = sig->length_bits;
    raw_bits &= mask_bits(n);
    if (sig->is_signed && n < 64u && ((raw_bits >> (n - 1u)) & 1u)) {
        raw_bits |= ~mask_bits(n); /* sign-extend */
    }
    int64_t r;
    memcpy(&r, &raw_bits, sizeof r); /* two's complement reinterpretation */
    return r;
}

double dbc_signal_raw_to_phys(const dbc_signal *sig, uint64_t raw_bits)
{
    if (!sig_ok(sig)) {
        return NAN;
    }
    double raw;
    if (sig->value_type == DBC_FLOAT32) {
        uint32_t b = (uint32_t)raw_bits;
        float f;
        memcpy(&f, &b, sizeof f);
        raw = (double)f;
    } else if (sig->value_type == DBC_FLOAT64) {
        memcpy(&raw, &raw_bits, sizeof raw);
    } else if (sig->is_signed) {
        raw = (double)dbc_signal_raw_as_int(sig, raw_bits);
    } else {
        raw = (double)(raw_bits & mask_bits(sig->length_bits));
    }
    return raw * sig->factor + sig->offset;
}

dbc_status dbc_signal_phys_to_raw(const dbc_signal *sig, double phys, uint64_t *raw_bits, unsigned *flags)
{
    unsigned fl = 0;
    if (flags) {
        *flags = 0;
    }
    if (!sig_ok(sig) || !raw_bits) {
        return DBC_EINVAL;
    }
    if (isnan(phys) && sig->value_type == DBC_INTEGER) {
        return DBC_EINVAL;
    }
    if (sig->min < sig->max && !isnan(phys)) {
        if (phys < sig->min) {
            phys = sig->min;
            fl |= DBC_SAT_RANGE;
        } else if (phys > sig->max) {
            phys = sig->max;
            fl |= DBC_SAT_RANGE;
        }
    }
    double raw = (phys - sig->offset) / sig->factor;
    if (sig->value_type == DBC_FLOAT64) {
        memcpy(raw_bits, &raw, sizeof raw);
    } else if (sig->value_type == DBC_FLOAT32) {
        if (raw > FLT_MAX) {
            raw = FLT_MAX;
            fl |= DBC_SAT_RAW;
        } else if (raw < -FLT_MAX) {
            raw = -FLT_MAX;
            fl |= DBC_SAT_RAW;
        }
        float f = (float)raw; /* NaN and +-inf stay what they are */
        uint32_t b;
        memcpy(&b, &f, sizeof b);
        *raw_bits = b;
    } else {
        if (isnan(raw)) { /* e.g. inf - inf with an infinite offset */
            return DBC_EINVAL;
        }
        const unsigned n = sig->length_bits;
        double r = round(raw); /* halves away from zero */
        if (sig->is_signed) {
            /* limits as exact doubles: -2^(n-1) and 2^(n-1) (exclusive) */
            double lo = -ldexp(1.0, (int)n - 1), hi = ldexp(1.0, (int)n - 1);
            int64_t v;
            if (r < lo) {
                v = n >= 64u ? INT64_MIN : -((int64_t)1 << (n - 1u));
                fl |= DBC_SAT_RAW;
            } else if (r >= hi) {
                v = n >= 64u ? INT64_MAX : ((int64_t)1 << (n - 1u)) - 1;
                fl |= DBC_SAT_RAW;
            } else {
                v = (int64_t)r;
            }
            uint64_t u;
            memcpy(&u, &v, sizeof u);
            *raw_bits = u & mask_bits(n);
        } else {
            double hi = ldexp(1.0, (int)n);
            uint64_t v;
            if (r < 0.0) {
                v = 0;
                fl |= DBC_SAT_RAW;
            } else if (r >= hi) {
                v = mask_bits(n);
                fl |= DBC_SAT_RAW;
            } else {
                v = (uint64_t)r;
            }
            *raw_bits = v;
        }
    }
    if (flags) {
        *flags = fl;
    }
    return fl ? DBC_SATURATED : DBC_OK;
}

dbc_status dbc_signal_encode(const dbc_signal *sig, double phys, uint8_t *data, size_t len_bytes, unsigned *flags)
{
    if (flags) {
        *flags = 0;
    }
    if (!sig_ok(sig) || !data) {
        return DBC_EINVAL;
    }
    if (len_bytes < sig->bytes_needed) {
        return DBC_NOT_PRESENT;
    }
    uint64_t raw;
    dbc_status st = dbc_signal_phys_to_raw(sig, phys, &raw, flags);
    if (st == DBC_EINVAL) {
        return st;
    }
    (void)dbc_raw_insert(sig, raw, data, len_bytes);
    return st;
}

dbc_status dbc_signal_decode(const dbc_signal *sig, const uint8_t *data, size_t len_bytes, double *phys)
{
    uint64_t raw;
    if (!phys) {
        return DBC_EINVAL;
    }
    dbc_status st = dbc_raw_extract(sig, data, len_bytes, &raw);
    if (st != DBC_OK) {
        return st;
    }
    *phys = dbc_signal_raw_to_phys(sig, raw);
    return DBC_OK;
}

/* Is `raw` one of the switch values that select multiplexed signal `s`? */
static bool mux_selects(const dbc_signal *s, uint64_t raw)
{
    if (s->n_mux_ranges == 0) {
        return raw == s->mux_value;
    }
    for (size_t i = 0; i < s->n_mux_ranges; i++) {
        if (raw >= s->mux_ranges[i].lo && raw <= s->mux_ranges[i].hi) {
            return true;
        }
    }
    return false;
}

/* Is signal i of msg selected by its multiplexor chain? Each multiplexed
 * signal names its switch (mux_switch); an extended-multiplexing switch is
 * itself multiplexed, so the walk goes up until a plain signal. The switch
 * raw value comes from the frame (data != NULL) or from values[] (encoding).
 * At most n_signals steps (the parser rejects cycles; the bound guards
 * hand-made tables): bounded time, no allocation. */
static bool mux_active(const dbc_message *msg, size_t i, const uint8_t *data, size_t len, const double *values)
{
    const dbc_signal *cur = &msg->signals[i];
    for (size_t steps = 0; cur->mux_role == DBC_MUX_MULTIPLEXED; steps++) {
        long w = cur->mux_switch;
        if (w < 0 || (size_t)w >= msg->n_signals || steps >= msg->n_signals) {
            return false;
        }
        const dbc_signal *sw = &msg->signals[w];
        uint64_t raw = 0;
        if (data) {
            if (dbc_raw_extract(sw, data, len, &raw) != DBC_OK) {
                return false;
            }
        } else if (dbc_signal_phys_to_raw(sw, values[w], &raw, NULL) == DBC_EINVAL) {
            return false;
        }
        if (!mux_selects(cur, raw)) {
            return false;
        }
        cur = sw;
    }
    return true;
}

dbc_status dbc_message_encode(const dbc_message *msg, const double *values, uint8_t *data, size_t cap,
                              size_t *len_out, size_t *n_saturated)
{
    if (n_saturated) {
        *n_saturated = 0;
    }
    if (!msg || (!values && msg->n_signals > 0) || !data || cap < msg->dlc_bytes) {
        return DBC_EINVAL;
    }
    const size_t len = msg->dlc_bytes;
    memset(data, 0, len);
    if (msg->mux_index >= 0 && (size_t)msg->mux_index < msg->n_signals) {
        uint64_t mux_raw = 0;
        if (dbc_signal_phys_to_raw(&msg->signals[msg->mux_index], values[msg->mux_index], &mux_raw, NULL) ==
            DBC_EINVAL) {
            return DBC_EINVAL; /* NaN for the main multiplexor: nothing can be selected */
        }
    }
    size_t sat = 0;
    dbc_status result = DBC_OK;
    for (size_t i = 0; i < msg->n_signals; i++) {
        const dbc_signal *s = &msg->signals[i];
        if (s->mux_role == DBC_MUX_MULTIPLEXED && !mux_active(msg, i, NULL, 0, values)) {
            continue;
        }
        dbc_status st = dbc_signal_encode(s, values[i], data, len, NULL);
        if (st == DBC_EINVAL) {
            return DBC_EINVAL;
        }
        if (st == DBC_SATURATED) {
            sat++;
            result = DBC_SATURATED;
        }
        /* DBC_NOT_PRESENT: the DBC places the signal beyond the message's DLC;
         * it cannot be sent in this frame and is left out. */
    }
    if (len_out) {
        *len_out = len;
    }
    if (n_saturated) {
        *n_saturated = sat;
    }
    return result;
}

int dbc_message_decode(const dbc_message *msg, const uint8_t *data, size_t len_bytes, double *values,
                       uint8_t *present)
{
    if (!msg || (!data && len_bytes > 0) || (msg->n_signals > 0 && (!values || !present))) {
        return -1;
    }
    int n = 0;
    static const uint8_t k_none[1] = {0}; /* mux_active tells frame from values by data != NULL */
    for (size_t i = 0; i < msg->n_signals; i++) {
        const dbc_signal *s = &msg->signals[i];
        present[i] = 0;
        if (s->mux_role == DBC_MUX_MULTIPLEXED && !mux_active(msg, i, data ? data : k_none, len_bytes, NULL)) {
            continue;
        }
        if (dbc_signal_decode(s, data, len_bytes, &values[i]) == DBC_OK) {
            present[i] = 1;
            n++;
        }
    }
    return n;
}

unsigned dbc_checksum_sum8(const dbc_signal *cks, const uint8_t *data, size_t len_bytes)
{
    if (!cks || !data || len_bytes > DBC_MAX_FRAME_BYTES || !sig_ok(cks)) {
        return 0;
    }
    uint8_t mask[DBC_MAX_FRAME_BYTES] = {0};
    (void)dbc_raw_insert(cks, UINT64_MAX, mask, len_bytes);
    unsigned sum = 0;
    for (size_t i = 0; i < len_bytes; i++) {
        if (mask[i] == 0) {
            sum += data[i];
        }
    }
    return sum & (unsigned)mask_bits(cks->length_bits < 8u ? cks->length_bits : 8u);
}

/* ---- bus load ---------------------------------------------------------------- */

unsigned dbc_frame_bits(bool extended, unsigned dlc_bytes, dbc_bits_mode mode)
{
    if (dlc_bytes > 8u) {
        return 0;
    }
    const unsigned n8 = 8u * dlc_bytes;
    switch (mode) {
    case DBC_BITS_CANUTILS:
        return ((extended ? 389u : 269u) + 48u * dlc_bytes) / 5u;
    case DBC_BITS_NO_STUFFING:
        return (extended ? 67u : 47u) + n8;
    case DBC_BITS_DAVIS:
    default: {
        const unsigned g = extended ? 54u : 34u;
        return g + n8 + 13u + (g + n8 - 1u) / 4u;
    }
    }
}

double dbc_bus_load(const dbc_db *db, double bitrate_bps, dbc_bits_mode mode, size_t *n_uncounted)
{
    if (n_uncounted) {
        *n_uncounted = 0;
    }
    if (!db || !(bitrate_bps > 0.0)) {
        return -1.0;
    }
    double bits_per_s = 0.0;
    size_t unc = 0;
    for (size_t i = 0; i < db->n_messages; i++) {
        const dbc_message *m = &db->messages[i];
        if (m->cycle_time_ms <= 0) {
            unc++;
            continue;
        }
        if (m->dlc_bytes > 8u) { /* CAN FD frame: not modelled */
            unc++;
            continue;
        }
        /* a send-on-change message: its whole bucket and a second of refill on top (dbc.h) */
        double per_s = 1000.0 / (double)m->cycle_time_ms + (double)m->spont_rate_per_s + (double)m->spont_burst;
        bits_per_s += (double)dbc_frame_bits(m->extended, m->dlc_bytes, mode) * per_s;
    }
    if (n_uncounted) {
        *n_uncounted = unc;
    }
    return bits_per_s / bitrate_bps;
}
