/* dbc_fixture.h — the cmocka group fixture the DBC tests share: one parsed
 * database in g_db for the whole test program. */
#ifndef AIRBRAKE_TESTS_DBC_FIXTURE_H
#define AIRBRAKE_TESTS_DBC_FIXTURE_H

#include <stdio.h>
#include <stdlib.h>

#include "dbc.h"

static dbc_db *g_db;

/* Keeps db as g_db, or fails the group with the parser's message. */
static inline int fixture_keep(dbc_db *db, const dbc_error *err)
{
    if (!db) {
        fail_msg("%s", err->text);
        return -1;
    }
    g_db = db;
    return 0;
}

/* Parses $AIRBRAKE_SOURCE_DIR/dbc/airbrake.dbc (the shipped default). */
static inline int setup_default_dbc(void **state)
{
    (void)state;
    const char *top = getenv("AIRBRAKE_SOURCE_DIR");
    char path[4096];
    (void)snprintf(path, sizeof path, "%s/dbc/airbrake.dbc", top ? top : ".");
    dbc_error err = {0};
    return fixture_keep(dbc_parse_file(path, &err), &err);
}

static inline int teardown_dbc(void **state)
{
    (void)state;
    dbc_free(g_db);
    g_db = NULL;
    return 0;
}

#endif
