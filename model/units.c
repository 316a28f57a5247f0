/* units.c — the one table of units and quantities with units in text ("18 L", "7.427 bar"); units.h. */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "units.h"

typedef struct unit { ab_dim dim; const char *name; double scale, offset; } unit;

/* si = value * scale + offset */
static const unit units[] = {
    {AB_DIM_PRESSURE, "Pa", 1.0, 0},
    {AB_DIM_PRESSURE, "kPa", 1e3, 0},
    {AB_DIM_PRESSURE, "MPa", 1e6, 0},
    {AB_DIM_PRESSURE, "bar", 1e5, 0},
    {AB_DIM_PRESSURE, "mbar", 1e2, 0},
    {AB_DIM_PRESSURE, "psi", AB_PA_PER_PSI, 0},
    {AB_DIM_VOLUME, "m3", 1.0, 0},
    {AB_DIM_VOLUME, "L", 1e-3, 0},
    {AB_DIM_VOLUME, "l", 1e-3, 0},
    {AB_DIM_VOLUME, "dm3", 1e-3, 0},
    {AB_DIM_VOLUME, "cm3", 1e-6, 0},
    {AB_DIM_VOLUME, "mL", 1e-6, 0},
    {AB_DIM_AREA, "m2", 1.0, 0},
    {AB_DIM_AREA, "cm2", 1e-4, 0},
    {AB_DIM_AREA, "mm2", 1e-6, 0},
    {AB_DIM_LENGTH, "m", 1.0, 0},
    {AB_DIM_LENGTH, "cm", 1e-2, 0},
    {AB_DIM_LENGTH, "mm", 1e-3, 0},
    {AB_DIM_LENGTH, "um", 1e-6, 0},
    {AB_DIM_MASS, "kg", 1.0, 0},
    {AB_DIM_MASS, "g", 1e-3, 0},
    {AB_DIM_FORCE, "N", 1.0, 0},
    {AB_DIM_FORCE, "kN", 1e3, 0},
    {AB_DIM_FORCE, "daN", 10.0, 0},
    {AB_DIM_DAMPING, "N*s/m", 1.0, 0},
    {AB_DIM_DAMPING, "Ns/m", 1.0, 0},
    {AB_DIM_DAMPING, "N.s/m", 1.0, 0},
    {AB_DIM_STIFFNESS, "N/m", 1.0, 0},
    {AB_DIM_STIFFNESS, "N/mm", 1e3, 0},
    {AB_DIM_TIME, "s", 1.0, 0},
    {AB_DIM_TIME, "ms", 1e-3, 0},
    {AB_DIM_TIME, "us", 1e-6, 0},
    {AB_DIM_TEMPERATURE, "K", 1.0, 0},
    {AB_DIM_TEMPERATURE, "degC", 1.0, 273.15},
    {AB_DIM_GAS_CONSTANT, "J/(kg*K)", 1.0, 0},
    {AB_DIM_GAS_CONSTANT, "J/kg/K", 1.0, 0},
    {AB_DIM_GAS_CONSTANT, "N*m/(kg*K)", 1.0, 0},
    {AB_DIM_NONE, "-", 1.0, 0},
    {AB_DIM_COUNT, "pcs", 1.0, 0},
    {AB_DIM_MASS_FLOW, "kg/s", 1.0, 0},
    {AB_DIM_MASS_FLOW, "g/s", 1e-3, 0},
    {AB_DIM_PERCENT, "%", 1.0, 0},
    {AB_DIM_SPEED, "m/s", 1.0, 0},
    {AB_DIM_SPEED, "km/h", 1.0 / 3.6, 0},
    {AB_DIM_ACCELERATION, "m/s2", 1.0, 0},
    {AB_DIM_ACCELERATION, "m/s^2", 1.0, 0},
    {AB_DIM_RATIO, "1", 1.0, 0},
    {AB_DIM_RATIO, "", 1.0, 0},
    {AB_DIM_RATIO, "%", 1e-2, 0},
};
enum { N_UNITS = sizeof units / sizeof units[0] };

int ab_unit_find(ab_dim dim, const char *name, int nocase, double *scale, double *offset)
{
    for (int i = 0; i < N_UNITS; i++)
        if (units[i].dim == dim && (nocase ? strcasecmp(units[i].name, name) : strcmp(units[i].name, name)) == 0) {
            *scale = units[i].scale;
            *offset = units[i].offset;
            return 0;
        }
    return -1;
}

int ab_dim_of_si(const char *si)
{
    for (int i = 0; i < N_UNITS; i++)
        if (strcmp(units[i].name, si) == 0 && units[i].scale == 1.0 && units[i].offset == 0)
            return (int)units[i].dim;
    return -1;
}

const char *ab_dim_si(ab_dim dim)
{
    for (int i = 0; i < N_UNITS; i++)
        if (units[i].dim == dim) return units[i].name;
    return "-";
}

const char *ab_dim_units(ab_dim dim)
{
    switch (dim) {
    case AB_DIM_PRESSURE: return "Pa, kPa, MPa, bar, mbar, psi";
    case AB_DIM_VOLUME: return "m3, L, dm3, cm3, mL";
    case AB_DIM_AREA: return "m2, cm2, mm2";
    case AB_DIM_LENGTH:
        return "m, cm, mm, um";
    case AB_DIM_MASS: return "kg, g";
    case AB_DIM_FORCE:
        return "N, kN, daN";
    case AB_DIM_DAMPING: return "N*s/m";
    case AB_DIM_STIFFNESS: return "N/m, N/mm";
    case AB_DIM_TIME:
        return "s, ms, us";
    case AB_DIM_TEMPERATURE: return "K, degC";
    case AB_DIM_GAS_CONSTANT: return "J/(kg*K)";
    case AB_DIM_COUNT: return "a whole number (pcs)";
    case AB_DIM_NONE: return "a plain number";
    case AB_DIM_MASS_FLOW: return "kg/s, g/s";
    case AB_DIM_PERCENT:
        return "%";
    case AB_DIM_SPEED:
        return "m/s, km/h";
    case AB_DIM_ACCELERATION:
        return "m/s2, m/s^2";
    case AB_DIM_RATIO:
        return "1 (or no unit), %";
    }
    return "?";
}

int ab_parse_quantity(const char *text, ab_dim dim, double *si, char *err, size_t errlen)
{
    const char *s = text;
    while (isspace((unsigned char)*s)) s++;
    if (*s == '\0') { snprintf(err, errlen, "empty value (expected a number with %s)", ab_dim_units(dim)); return -1; }
    char *end = NULL;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || errno == ERANGE || !isfinite(v)) {
        snprintf(err, errlen, "'%s' is not a finite number (expected e.g. '1.5 %s'; units: %s)",
                 text, ab_dim_si(dim), ab_dim_units(dim));
        return -1;
    }
    while (isspace((unsigned char)*end)) end++;
    char u[32];
    size_t n = strlen(end);
    while (n > 0 && isspace((unsigned char)end[n - 1])) n--;
    if (n >= sizeof u) { snprintf(err, errlen, "unit '%.*s' is too long (units: %s)", (int)n, end, ab_dim_units(dim)); return -1; }
    memcpy(u, end, n);
    u[n] = '\0';
    if (n == 0) {
        if (dim == AB_DIM_COUNT && v != floor(v)) {
            snprintf(err, errlen, "'%s' is not a whole number", text);
            return -1;
        }
        *si = v;
        return 0;
    }
    for (int i = 0; i < N_UNITS; i++) {
        if (units[i].dim == dim && strcmp(units[i].name, u) == 0) {
            *si = v * units[i].scale + units[i].offset;
            return 0;
        }
    }
    snprintf(err, errlen, "unit '%s' is not a unit of %s (valid: %s, or none for %s)", u,
             dim == AB_DIM_PRESSURE ? "pressure" : dim == AB_DIM_VOLUME ? "volume"
             : dim == AB_DIM_AREA ? "area" : dim == AB_DIM_LENGTH ? "length"
             : dim == AB_DIM_MASS ? "mass" : dim == AB_DIM_FORCE ? "force"
             : dim == AB_DIM_TIME ? "time" : dim == AB_DIM_MASS_FLOW ? "mass flow" : "this quantity",
             ab_dim_units(dim), ab_dim_si(dim));
    return -1;
}
