/* j1939_xbr.c — XBR codec (j1939_xbr.h). */
#include <math.h>

#include "j1939_xbr.h"

const char *xbr_status_text(xbr_status s)
{
    switch (s) {
    case XBR_OK: return "ok";
    case XBR_BAD_LENGTH: return "XBR frame shorter than 8 bytes";
    case XBR_BAD_PGN: return "identifier is not PGN 1024 (XBR)";
    case XBR_BAD_CHECKSUM: return "XBR checksum mismatch";
    case XBR_DEMAND_NA: return "XBR demand not available (raw above 0xFAFF)";
    case XBR_URGENCY_NA: return "XBR urgency not available (raw above 250)";
    case XBR_OUT_OF_RANGE: return "XBR field out of range";
    }
    return "?";
}

uint32_t xbr_id(unsigned priority, unsigned da, unsigned sa)
{
    return ((priority & 7u) << 26) | ((XBR_PGN >> 8) << 16) | ((da & 0xFFu) << 8) | (sa & 0xFFu);
}

unsigned xbr_checksum(const uint8_t data[8], uint32_t id29)
{
    unsigned s = 0;
    for (int i = 0; i < 7; i++) s += data[i];
    s += data[7] & 0x0Fu;
    for (int k = 0; k < 4; k++) s += (id29 >> (8 * k)) & 0xFFu;
    return ((s >> 4) + s) & 0x0Fu;
}

/* PDU1 (PF < 240): the PGN's low byte is the destination, not part of the PGN */
static int is_xbr(uint32_t id29) { return ((id29 >> 16) & 0x3FFu) == (XBR_PGN >> 8); }

xbr_status xbr_decode(uint32_t id29, const uint8_t *data, unsigned len, xbr_msg *m)
{
    if (len < 8) { *m = (xbr_msg){0}; return XBR_BAD_LENGTH; }   /* nothing read: all zero (j1939_xbr.h) */
    unsigned raw = (unsigned)data[0] | ((unsigned)data[1] << 8);
    m->demand_m_s2 = raw * XBR_DEMAND_RES + XBR_DEMAND_OFFSET;
    m->ebi_mode = data[2] & 3u;
    m->priority = (data[2] >> 2) & 3u;
    m->control_mode = (data[2] >> 4) & 3u;
    m->urgency_pct = data[3] * XBR_URGENCY_RES;
    m->counter = data[7] & 0x0Fu;
    m->checksum = data[7] >> 4;
    if (!is_xbr(id29)) return XBR_BAD_PGN;
    if (m->checksum != xbr_checksum(data, id29)) return XBR_BAD_CHECKSUM;
    if (raw > XBR_DEMAND_RAW_MAX) return XBR_DEMAND_NA;
    if (data[3] > 250) return XBR_URGENCY_NA;
    return XBR_OK;
}

xbr_status xbr_encode(const xbr_msg *m, uint32_t id29, uint8_t data[8])
{
    double r = round((m->demand_m_s2 - XBR_DEMAND_OFFSET) / XBR_DEMAND_RES);
    double u = round(m->urgency_pct / XBR_URGENCY_RES);
    if (!is_xbr(id29)) return XBR_BAD_PGN;
    if (!(r >= 0 && r <= XBR_DEMAND_RAW_MAX) || !(u >= 0 && u <= 250) || m->ebi_mode > 3 || m->priority > 3
        || m->control_mode > 3 || m->counter > 15)
        return XBR_OUT_OF_RANGE;
    unsigned raw = (unsigned)r;
    data[0] = (uint8_t)(raw & 0xFFu);
    data[1] = (uint8_t)(raw >> 8);
    data[2] = (uint8_t)(0xC0u | (m->control_mode << 4) | (m->priority << 2) | m->ebi_mode);   /* bits 7-8 reserved: 1 */
    data[3] = (uint8_t)u;
    data[4] = data[5] = data[6] = 0xFF;
    data[7] = (uint8_t)m->counter;
    data[7] = (uint8_t)(data[7] | (xbr_checksum(data, id29) << 4));
    return XBR_OK;
}
