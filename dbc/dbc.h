/* dbc: CAN signal databases (Vector DBC files) and the signal codec.
 *
 * This layer knows signals: names, bit positions, scaling, units. It moves no
 * frames (that is can/) and knows nothing of the brake physics (that is model/).
 *
 * Two halves with different rules:
 *
 *  1. Parsing (dbc_parse_file, dbc_parse_string) allocates; do it before the
 *     real-time loop starts and release with dbc_free(). Problems say where
 *     (file:line:column) and what was expected. By default the parser loads
 *     what can be loaded, as the tools users know do: a statement (line,
 *     message) it cannot read is skipped with a warning in dbc_db.warnings;
 *     DBC_PARSE_STRICT makes the first warning an error. Hard errors remain
 *     only for input that is not a DBC text at all (NUL bytes, unreadable
 *     file, out of memory).
 *
 *  2. The codec (dbc_signal_encode/decode, dbc_message_encode/decode, the
 *     dbc_raw_* helpers) never allocates, takes no locks, makes no system call
 *     and runs in bounded time: O(signal length) <= 64 bit steps per signal,
 *     O(number of signals) per message. The 1 kHz loop may call it.
 *
 * Supported DBC subset:
 *   VERSION, NS_ (skipped), BS_, BU_, BO_, SG_ (Intel @1 and Motorola @0,
 *   +/-, factor, offset, [min|max], unit, receivers, multiplexing M / m<N>,
 *   several M in one message, extended multiplexing m<N>M with SG_MUL_VAL_
 *   ranges), BU_ node lists over several lines, SIG_VALTYPE_ (1 = IEEE
 *   float, 2 = IEEE double), VAL_, VAL_TABLE_, CM_ (global, BU_, BO_, SG_),
 *   BA_DEF_, BA_DEF_DEF_, BA_ (any name; GenMsgCycleTime and GenMsgSendType
 *   are also resolved into dbc_message fields, BA_DEF_DEF_ defaults applied).
 *   SG_MUL_VAL_ (extended multiplexing: which switch selects a signal, for
 *   which raw value ranges). The pseudo-message VECTOR__INDEPENDENT_SIG_MSG
 *   (ID 0xC0000000, signals that belong to no frame) is not a frame and is
 *   dropped with its signals, as canmatrix does.
 *   Anything else (BO_TX_BU_, SIG_GROUP_, EV_, ...) is skipped up to its ';'.
 *
 * Breaks of the format that real files contain load with a warning:
 *   29-bit IDs written without bit 31 (an ID 0x800..0x1FFFFFFF is read as
 *   29-bit), two messages with the same ID (both kept; decoding uses the
 *   first, references by ID go to the last that has the named signal, as
 *   canmatrix does), CM_ SG_ without a signal name (comment dropped), names
 *   starting with a digit (kept as written).
 *
 * Bit numbering (the DBC convention, byte k holds bits 8k..8k+7, bit 0 = LSB):
 *
 *      byte 0                  byte 1
 *   7  6  5  4  3  2  1  0 | 15 14 13 12 11 10  9  8 | ...
 *
 *   Intel (@1):    start bit = position of the value's LSB; the value grows
 *                  towards higher bit numbers (and higher bytes).
 *   Motorola (@0): start bit = position of the value's MSB ("sawtooth"): the
 *                  value continues to lower bit numbers in the same byte, then
 *                  to bit 7 of the next byte. Example `SG_ X : 7|16@0+`
 *                  puts X's MSB in byte 0 bit 7 and its LSB in byte 1 bit 0.
 *
 * Extended (29-bit) IDs have bit 31 set in the file (`BO_ 2565865982 EBC1`
 * = 0x18F001FE | 0x80000000). dbc_message.id is the wire ID (bit 31 removed)
 * and dbc_message.extended keeps the flag.
 */
#ifndef AIRBRAKE_DBC_DBC_H
#define AIRBRAKE_DBC_DBC_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Limits. A CAN FD frame carries at most 64 bytes, a classic frame 8. */
#define DBC_MAX_FRAME_BYTES 64u
#define DBC_MAX_SIGNAL_BITS 64u
#define DBC_MAX_NAME_LEN 1024u            /* identifiers longer than this are an error */
#define DBC_MAX_STRING_LEN 1048576u /* quoted strings (comments), 1 MiB */
#define DBC_MAX_FILE_BYTES 67108864u /* 64 MiB */

/* Where a parse or bind error happened and what was expected. `text` is the
 * complete human message, e.g.
 *   "my.dbc:12:31: expected '|' between start bit and length, found '@'" */
typedef struct dbc_error {
    unsigned line;   /* 1-based, 0 if not tied to a line */
    unsigned column; /* 1-based, in bytes */
    char text[512];
} dbc_error;

typedef enum dbc_byte_order { DBC_MOTOROLA = 0, DBC_INTEL = 1 } dbc_byte_order;
typedef enum dbc_value_type { DBC_INTEGER = 0, DBC_FLOAT32 = 1, DBC_FLOAT64 = 2 } dbc_value_type;
typedef enum dbc_mux_role {
    DBC_MUX_NONE = 0,   /* plain signal, always present */
    DBC_MUX_SWITCH,     /* "M": a multiplexor of its message (always present) */
    DBC_MUX_MULTIPLEXED /* "m<N>" (or "m<N>M"): present only when its switch signal is
                           present and has a raw value in its ranges (default [N, N]) */
} dbc_mux_role;

/* One SG_MUL_VAL_ range of switch raw values, inclusive. */
typedef struct dbc_mux_range {
    uint64_t lo, hi;
} dbc_mux_range;

/* One VAL_ / VAL_TABLE_ entry: raw value -> description. */
typedef struct dbc_value_desc {
    int64_t raw;
    char *text;
} dbc_value_desc;

/* Attribute definitions (BA_DEF_) and assigned values (BA_). */
typedef enum dbc_attr_object { DBC_OBJ_NETWORK, DBC_OBJ_NODE, DBC_OBJ_MESSAGE, DBC_OBJ_SIGNAL, DBC_OBJ_ENVVAR } dbc_attr_object;
typedef enum dbc_attr_type { DBC_ATTR_INT, DBC_ATTR_HEX, DBC_ATTR_FLOAT, DBC_ATTR_STRING, DBC_ATTR_ENUM } dbc_attr_type;

typedef struct dbc_attr_value {
    double number; /* INT, HEX, FLOAT, and ENUM (the index into the enum list) */
    char *string;  /* STRING, and ENUM (the enum entry's text); NULL otherwise */
} dbc_attr_value;

typedef struct dbc_attr_def {
    char *name;
    dbc_attr_object object;
    dbc_attr_type type;
    double min, max;           /* INT, HEX, FLOAT */
    char **enum_items;         /* ENUM */
    size_t n_enum_items;
    bool has_default;          /* from BA_DEF_DEF_ */
    dbc_attr_value default_value;
} dbc_attr_def;

/* An attribute assigned to one object: index into dbc_db.attr_defs + value. */
typedef struct dbc_attr {
    size_t def;
    dbc_attr_value value;
} dbc_attr;

typedef struct dbc_signal {
    char *name;
    unsigned start_bit;   /* as written in the file (see the numbering above) */
    unsigned length_bits; /* 1..64; 32 for FLOAT32, 64 for FLOAT64 */
    dbc_byte_order byte_order;
    bool is_signed;       /* two's complement (integer signals only) */
    dbc_value_type value_type;
    double factor, offset; /* physical = raw * factor + offset */
    double min, max;       /* physical range; encoding saturates to it when min < max */
    char *unit;            /* "" when none */
    char **receivers;
    size_t n_receivers;
    dbc_mux_role mux_role;
    uint64_t mux_value;        /* DBC_MUX_MULTIPLEXED: the multiplexor raw value N of m<N> */
    bool is_switch;            /* selects other signals: "M" or extended "m<N>M" */
    long mux_switch;           /* DBC_MUX_MULTIPLEXED: index in the message of the switch
                              signal that selects this one (SG_MUL_VAL_, else the
                              message's mux_index); -1: none (never decoded) */
    dbc_mux_range *mux_ranges; /* SG_MUL_VAL_ ranges; none: [mux_value, mux_value] */
    size_t n_mux_ranges;
    char *comment;         /* CM_ SG_, or NULL */
    dbc_value_desc *values; /* VAL_ */
    size_t n_values;
    dbc_attr *attrs;
    size_t n_attrs;
    unsigned bytes_needed; /* 1 + index of the highest byte the signal touches */
    unsigned line;         /* where it was defined */
} dbc_signal;

typedef struct dbc_message {
    char *name;
    uint32_t id;      /* wire ID: 11 or 29 bits, bit 31 of the file removed */
    bool extended;    /* 29-bit ID */
    unsigned dlc_bytes; /* as written after the name (0..64) */
    char *transmitter;
    dbc_signal *signals;
    size_t n_signals;
    long mux_index; /* index of the DBC_MUX_SWITCH signal that selects m<N> signals without
                         SG_MUL_VAL_ (the last M when there are several, as canmatrix
                         reads it), -1 if none */
    char *comment;
    dbc_attr *attrs;
    size_t n_attrs;
    int cycle_time_ms; /* GenMsgCycleTime (BA_ or BA_DEF_DEF_), 0 when absent */
    const char *send_type; /* GenMsgSendType text ("Cyclic", ...), "" when absent; points into the db */
    /* Send on change (a cyclic message also sent between its cycles when a
     * signal moved; rt.h, "Send on change"): the frames it may add are
     * bounded by a token bucket of spont_burst frames refilled at
     * spont_rate_per_s, at most one per delay_time_ms.  From the attributes
     * HilSpontRate, HilSpontBurst (this project's) and GenMsgDelayTime
     * (Vector's: the least time between two frames of the message); 0 when
     * absent. */
    int spont_rate_per_s, spont_burst, delay_time_ms;
    unsigned line;
} dbc_message;

typedef struct dbc_node {
    char *name;
    char *comment;
    dbc_attr *attrs;
    size_t n_attrs;
} dbc_node;

typedef struct dbc_value_table {
    char *name;
    dbc_value_desc *values;
    size_t n_values;
} dbc_value_table;

typedef struct dbc_db {
    char *source;  /* file name given to the parser (or "<string>") */
    char *version; /* VERSION string, "" when absent */
    char *comment; /* global CM_ */
    dbc_node *nodes;
    size_t n_nodes;
    dbc_message *messages;
    size_t n_messages;
    dbc_value_table *value_tables;
    size_t n_value_tables;
    dbc_attr_def *attr_defs;
    size_t n_attr_defs;
    dbc_attr *attrs; /* network attributes */
    size_t n_attrs;
    /* Things the parser skipped or could not attach (unknown keywords,
     * references to undefined messages), "file:line:col: ..." each. */
    char **warnings;
    size_t n_warnings;       /* at most DBC_MAX_WARNINGS kept ... */
    size_t n_warnings_total; /* ... of this many */
    size_t *by_id;           /* message indices sorted by (extended, id), then file order */
} dbc_db;

#define DBC_MAX_WARNINGS 200u
#define DBC_PARSE_STRICT 1u /* the first warning is an error (NULL, *err filled) */

/* ---- parsing (allocates) ------------------------------------------------ */

/* Parse `path`. On success returns a database to release with dbc_free() and
 * leaves *err untouched; on failure returns NULL and fills *err (err may be
 * NULL). Fails on: unreadable file, NUL bytes (not a text file), out of
 * memory. Statements it cannot read (syntax errors, float signals not 32/64
 * bits long, numbers that overflow in factor, offset, IDs, bit positions,
 * IDs beyond 29 bits) are skipped with a warning: a bad BO_ line drops its
 * message and the SG_ lines under it, a bad SG_ line its signal.
 * Warns (dbc_db.warnings) and goes on for: unknown keywords, references to
 * undefined messages/signals/nodes/attributes, signals reaching past their
 * message's DLC, min/max beyond the double range (taken as -+inf), a second
 * signal of the same name in a message (the first is kept), and
 * signals the codec cannot represent, which are skipped: length outside
 * 1..64, position past byte 63, factor 0. */
dbc_db *dbc_parse_file(const char *path, dbc_error *err);

/* Same, from memory: `text` need not be NUL-terminated; `len` bytes are read.
 * `source_name` is used in messages ("<string>" if NULL). */
dbc_db *dbc_parse_string(const char *text, size_t len, const char *source_name, dbc_error *err);

/* The same with flags (DBC_PARSE_STRICT, or 0 as above). */
dbc_db *dbc_parse_file_ex(const char *path, unsigned flags, dbc_error *err);
dbc_db *dbc_parse_string_ex(const char *text, size_t len, const char *source_name, unsigned flags, dbc_error *err);

/* Release everything. NULL is fine. */
void dbc_free(dbc_db *db);

/* ---- lookup (no allocation; linear in the number of messages/signals) ---- */

const dbc_message *dbc_find_message(const dbc_db *db, const char *name);
/* `id` is the wire ID; `extended` selects 29-bit. Binary search (log n); the
 * first message defined with that ID when several share it. */
const dbc_message *dbc_find_message_by_id(const dbc_db *db, uint32_t id, bool extended);
const dbc_signal *dbc_find_signal(const dbc_message *msg, const char *name);
/* Index of the signal in msg->signals, -1 if absent. */
long dbc_signal_index(const dbc_message *msg, const char *name);
/* Value of attribute `name` on an object's attrs, falling back to the
 * BA_DEF_DEF_ default. NULL when neither exists. */
const dbc_attr_value *dbc_attr_get(const dbc_db *db, const dbc_attr *attrs, size_t n_attrs, const char *name);
/* VAL_ text for a raw value, NULL when none. */
const char *dbc_value_text(const dbc_signal *sig, int64_t raw);

/* ---- codec (no allocation, bounded time) ---------------------------------- */

typedef enum dbc_status {
    DBC_OK = 0,
    DBC_SATURATED = 1,   /* written, but the value was clamped (see flags) */
    DBC_NOT_PRESENT = 2, /* decode: not inside the received bytes, or mux mismatch;
                            encode: the signal does not fit in the buffer */
    DBC_EINVAL = -1      /* NULL argument, or NaN for an integer signal */
} dbc_status;

/* Saturation flags reported by dbc_signal_encode. */
#define DBC_SAT_RANGE 1u /* physical value clamped to [min, max] */
#define DBC_SAT_RAW 2u   /* raw value clamped to what length/signedness can hold */

/* Physical value -> raw bit pattern (low length_bits bits; two's complement
 * for signed; IEEE bits for floats). Steps:
 *   1. when min < max, clamp phys to [min, max]                 (DBC_SAT_RANGE)
 *   2. raw = (phys - offset) / factor
 *   3. integers: round to nearest, halves away from zero
 *      (52.8 with factor 0.025 -> 2112); clamp to 0..2^n-1 or
 *      -2^(n-1)..2^(n-1)-1                                       (DBC_SAT_RAW)
 *      floats: FLOAT32 clamps finite values to +-FLT_MAX          (DBC_SAT_RAW)
 * Returns DBC_OK, DBC_SATURATED (flags say which), or DBC_EINVAL for NaN on
 * an integer signal. `flags` may be NULL. Note raw values above 2^53 are not
 * all reachable through a double: use dbc_raw_insert for exact 64-bit work. */
dbc_status dbc_signal_phys_to_raw(const dbc_signal *sig, double phys, uint64_t *raw_bits, unsigned *flags);

/* Raw bit pattern -> physical value (sign-extends signed integers). NaN for a
 * NULL or malformed signal (length outside 1..64). */
double dbc_signal_raw_to_phys(const dbc_signal *sig, uint64_t raw_bits);

/* Raw signed/unsigned integer value of a raw bit pattern (sign-extended);
 * 0 for a NULL or malformed signal. */
int64_t dbc_signal_raw_as_int(const dbc_signal *sig, uint64_t raw_bits);

/* Write the low length_bits of raw_bits into data[0..len_bytes) at the
 * signal's position, leaving all other bits untouched. DBC_NOT_PRESENT when
 * the signal does not fit in len_bytes. */
dbc_status dbc_raw_insert(const dbc_signal *sig, uint64_t raw_bits, uint8_t *data, size_t len_bytes);

/* Read the signal's raw bits from data[0..len_bytes). DBC_NOT_PRESENT when
 * the signal is not completely inside the len_bytes received (the DLC). */
dbc_status dbc_raw_extract(const dbc_signal *sig, const uint8_t *data, size_t len_bytes, uint64_t *raw_bits);

/* phys_to_raw + raw_insert. Returns DBC_OK, DBC_SATURATED (written, clamped),
 * DBC_NOT_PRESENT (does not fit, nothing written) or DBC_EINVAL. */
dbc_status dbc_signal_encode(const dbc_signal *sig, double phys, uint8_t *data, size_t len_bytes, unsigned *flags);

/* raw_extract + raw_to_phys. Does not look at multiplexing (see the message
 * functions). */
dbc_status dbc_signal_decode(const dbc_signal *sig, const uint8_t *data, size_t len_bytes, double *phys);

/* Encode a whole message. values[i] is the physical value of msg->signals[i].
 * The output is msg->dlc_bytes long (*len_out), zero-filled first. For a
 * multiplexed message the multiplexors are encoded from their values and only
 * the m<N> signals their chain selects are written (the switch's raw value is
 * N, or in a SG_MUL_VAL_ range; for extended multiplexing the switch itself
 * selected in turn).
 * `cap` must be >= msg->dlc_bytes. Returns DBC_OK, DBC_SATURATED if any
 * signal was clamped (n_saturated counts them, may be NULL), DBC_EINVAL on a
 * NULL argument, too small a buffer or NaN for an integer signal. */
dbc_status dbc_message_encode(const dbc_message *msg, const double *values, uint8_t *data, size_t cap,
                              size_t *len_out, size_t *n_saturated);

/* Decode a received frame of len_bytes (its DLC) into values[i] for
 * msg->signals[i]; present[i] is set to 1 when signal i was decoded and 0
 * when it was not fully inside the received bytes or its multiplexor value
 * did not match (values[i] is then left untouched). Returns the number of
 * signals decoded, or -1 on a NULL argument. */
int dbc_message_decode(const dbc_message *msg, const uint8_t *data, size_t len_bytes, double *values,
                       uint8_t *present);

/* The sum-of-bytes checksum many proprietary messages carry (e.g.
 * dbc/airbrake.dbc's PedalCmd_Checksum: "sum of bytes 0..6 modulo 256"):
 * the sum of the bytes of data[0..len_bytes) that signal `cks` does not
 * touch, modulo 2^length_bits (at most 2^8). No allocation. */
unsigned dbc_checksum_sum8(const dbc_signal *cks, const uint8_t *data, size_t len_bytes);

/* ---- bus load ------------------------------------------------------------ */

/* Length in bits of one classic CAN data frame with `dlc_bytes` (0..8) data
 * bytes, including the 3-bit interframe space. Two worst-case bounds exist
 * and they differ, so both are offered:
 *
 *   DBC_BITS_CANUTILS: can-utils canframelen.c, CFL_WORSTCASE:
 *       (269 + 48 n) / 5  (11-bit ID)      (389 + 48 n) / 5  (29-bit ID)
 *       8 bytes: 130 / 154 bits  (integer division as in can-utils)
 *   DBC_BITS_DAVIS: Davis, Burns, Bril, Lukkien, "Controller Area Network
 *       (CAN) schedulability analysis: Refuted, revisited and revised" (2007):
 *       g + 8n + 13 + floor((g + 8n - 1) / 4), g = 34 (11-bit) or 54 (29-bit)
 *       8 bytes: 135 / 160 bits (a stuff bit every 4 bits after the first 5)
 *   DBC_BITS_NO_STUFFING: 47 + 8n / 67 + 8n (8 bytes: 111 / 131 bits)
 *
 * DBC_BITS_DAVIS is the larger (safe) bound and the default. Returns 0 for
 * dlc_bytes > 8 (CAN FD is not modelled). */
typedef enum dbc_bits_mode { DBC_BITS_DAVIS = 0, DBC_BITS_CANUTILS, DBC_BITS_NO_STUFFING } dbc_bits_mode;
unsigned dbc_frame_bits(bool extended, unsigned dlc_bytes, dbc_bits_mode mode);

/* Bus load of all messages with a cycle time > 0, as a fraction of
 * bitrate_bps (0.25 = 25 %): sum over messages of
 * dbc_frame_bits(mode) * (1000 / cycle_time_ms + spont_rate_per_s +
 * spont_burst), divided by bitrate_bps: the most frames a message sends in
 * any one-second window (a send-on-change message's full bucket plus a
 * second of refill on top of its cycle).
 * Messages without a cycle time (event messages) and CAN FD messages
 * (> 8 bytes) are not counted; their number goes to *n_uncounted (may be NULL). Returns -1 for bitrate <= 0. */
double dbc_bus_load(const dbc_db *db, double bitrate_bps, dbc_bits_mode mode, size_t *n_uncounted);

#ifdef __cplusplus
}
#endif
#endif
