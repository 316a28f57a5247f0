/* socketcan_err.c: error-frame decoding and construction (pure functions).
 * Bit layout: see the diagram in socketcan.h and <linux/can/error.h>. */
#include "socketcan.h"

#include <errno.h>
#include <linux/can/error.h>
#include <string.h>

int can_err_decode(const struct can_frame *frame, struct can_err_counters *c)
{
    if (frame == NULL || c == NULL || (frame->can_id & CAN_ERR_FLAG) == 0U) {
        errno = EINVAL;
        return -1;
    }
    const canid_t cls = frame->can_id & CAN_ERR_MASK;
    const bool have_data = frame->len >= CAN_ERR_DLC;
    const uint8_t *d = frame->data;

    c->frames++;
    if (!have_data)
        c->malformed++;
    if (cls & CAN_ERR_TX_TIMEOUT)
        c->tx_timeout++;
    if (cls & CAN_ERR_LOSTARB) {
        c->lost_arbitration++;
        if (have_data)
            c->last_lostarb_bit = d[0];
    }
    bool warning = false, passive = false, active = false;
    if (cls & CAN_ERR_CRTL) {
        c->controller++;
        if (have_data) {
            if (d[1] & CAN_ERR_CRTL_RX_OVERFLOW)
                c->rx_overflow++;
            if (d[1] & CAN_ERR_CRTL_TX_OVERFLOW)
                c->tx_overflow++;
            warning = (d[1] & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0;
            passive = (d[1] & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0;
            active = (d[1] & CAN_ERR_CRTL_ACTIVE) != 0;
            if (warning)
                c->error_warning++;
            if (passive)
                c->error_passive++;
            if (active)
                c->back_to_active++;
        }
    }
    if (cls & CAN_ERR_PROT) {
        c->protocol++;
        if (have_data) {
            c->last_prot_type = d[2];
            c->last_prot_location = d[3];
        }
    }
    if (cls & CAN_ERR_TRX) {
        c->transceiver++;
        if (have_data)
            c->last_trx_status = d[4];
    }
    if (cls & CAN_ERR_ACK)
        c->ack++;
    if (cls & CAN_ERR_BUSOFF)
        c->bus_off++;
    if (cls & CAN_ERR_BUSERROR)
        c->bus_error++;
    if (cls & CAN_ERR_RESTARTED)
        c->restarted++;
    if ((cls & CAN_ERR_CNT) && have_data) {
        c->counters_valid = true;
        c->tx_error_count = d[6];
        c->rx_error_count = d[7];
    }

    if (cls & CAN_ERR_BUSOFF)
        c->state = CAN_BUS_STATE_BUS_OFF;
    else if (passive)
        c->state = CAN_BUS_STATE_PASSIVE;
    else if (warning)
        c->state = CAN_BUS_STATE_WARNING;
    else if (active || (cls & CAN_ERR_RESTARTED))
        c->state = CAN_BUS_STATE_ACTIVE;
    return 0;
}

const char *can_bus_state_name(enum can_bus_state state)
{
    switch (state) {
    case CAN_BUS_STATE_ACTIVE: return "error-active";
    case CAN_BUS_STATE_WARNING: return "error-warning";
    case CAN_BUS_STATE_PASSIVE: return "error-passive";
    case CAN_BUS_STATE_BUS_OFF: return "bus-off";
    case CAN_BUS_STATE_UNKNOWN: break;
    }
    return "unknown";
}

static const char *const kind_names[CAN_ERRK_COUNT] = {
    [CAN_ERRK_BUSOFF] = "bus-off",
    [CAN_ERRK_PASSIVE] = "passive",
    [CAN_ERRK_WARNING] = "warning",
    [CAN_ERRK_ACTIVE] = "active",
    [CAN_ERRK_RESTARTED] = "restarted",
    [CAN_ERRK_LOSTARB] = "lostarb",
    [CAN_ERRK_PROT] = "prot",
    [CAN_ERRK_TRX] = "trx",
    [CAN_ERRK_ACK] = "ack",
    [CAN_ERRK_TX_TIMEOUT] = "tx-timeout",
    [CAN_ERRK_RX_OVERFLOW] = "rx-overflow",
};

const char *can_err_kind_name(enum can_err_kind kind)
{
    if ((unsigned)kind >= (unsigned)CAN_ERRK_COUNT)
        return NULL;
    return kind_names[kind];
}

int can_err_kind_parse(const char *name, enum can_err_kind *kind)
{
    if (name != NULL && kind != NULL) {
        for (unsigned i = 0; i < (unsigned)CAN_ERRK_COUNT; i++) {
            if (strcmp(name, kind_names[i]) == 0) {
                *kind = (enum can_err_kind)i;
                return 0;
            }
        }
    }
    errno = EINVAL;
    return -1;
}

int can_err_frame_build(enum can_err_kind kind, uint8_t arg, struct can_frame *out)
{
    if (out == NULL || (unsigned)kind >= (unsigned)CAN_ERRK_COUNT) {
        errno = EINVAL;
        return -1;
    }
    memset(out, 0, sizeof *out);
    out->len = CAN_ERR_DLC;
    canid_t cls = 0;
    switch (kind) {
    case CAN_ERRK_BUSOFF:
        cls = CAN_ERR_BUSOFF;
        break;
    case CAN_ERRK_PASSIVE:
        cls = CAN_ERR_CRTL | CAN_ERR_CNT;
        out->data[1] = CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE;
        out->data[6] = CAN_ERROR_PASSIVE_THRESHOLD;
        out->data[7] = CAN_ERROR_PASSIVE_THRESHOLD;
        break;
    case CAN_ERRK_WARNING:
        cls = CAN_ERR_CRTL | CAN_ERR_CNT;
        out->data[1] = CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING;
        out->data[6] = CAN_ERROR_WARNING_THRESHOLD;
        out->data[7] = CAN_ERROR_WARNING_THRESHOLD;
        break;
    case CAN_ERRK_ACTIVE:
        cls = CAN_ERR_CRTL | CAN_ERR_CNT;
        out->data[1] = CAN_ERR_CRTL_ACTIVE;
        break;
    case CAN_ERRK_RESTARTED:
        cls = CAN_ERR_RESTARTED;
        break;
    case CAN_ERRK_LOSTARB:
        cls = CAN_ERR_LOSTARB;
        out->data[0] = arg;
        break;
    case CAN_ERRK_PROT:
        cls = CAN_ERR_PROT;
        out->data[2] = CAN_ERR_PROT_STUFF;
        out->data[3] = CAN_ERR_PROT_LOC_DATA;
        break;
    case CAN_ERRK_TRX:
        cls = CAN_ERR_TRX;
        out->data[4] = CAN_ERR_TRX_CANH_NO_WIRE;
        break;
    case CAN_ERRK_ACK:
        cls = CAN_ERR_ACK;
        break;
    case CAN_ERRK_TX_TIMEOUT:
        cls = CAN_ERR_TX_TIMEOUT;
        break;
    case CAN_ERRK_RX_OVERFLOW:
        cls = CAN_ERR_CRTL;
        out->data[1] = CAN_ERR_CRTL_RX_OVERFLOW;
        break;
    case CAN_ERRK_COUNT:
        break;
    }
    out->can_id = CAN_ERR_FLAG | cls;
    return 0;
}
