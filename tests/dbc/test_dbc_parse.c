/* Parser tests: the DBC subset of dbc.h, and clean errors on bad input. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dbc.h"

static const char k_sample[] =
    "VERSION \"1.2\"\n"
    "\n"
    "NS_ :\n"
    "\tNS_DESC_\n"
    "\tCM_\n"
    "\tBA_DEF_\n"
    "\n"
    "BS_:\n"
    "\n"
    "BU_: ECU1 HIL Vector__XXX\n"
    "VAL_TABLE_ OnOff 1 \"On\" 0 \"Off\" ;\n"
    "\n"
    "BO_ 2565865982 EBC1: 8 ECU1\n"
    " SG_ BrakePedalPos : 8|8@1+ (0.4,0) [0|100] \"%\" HIL,ECU1\n"
    " SG_ AbsActive : 4|2@1+ (1,0) [0|3] \"\" Vector__XXX\n"
    "\n"
    "BO_ 291 Moto: 8 HIL\n"
    " SG_ Big : 7|16@0- (0.1,-5) [-100|100] \"bar\" ECU1\n"
    " SG_ Mux M : 63|8@0+ (1,0) [0|0] \"\" ECU1\n"
    " SG_ A m0 : 16|8@1+ (1,0) [0|0] \"\" ECU1\n"
    " SG_ B m1 : 16|16@1+ (1,0) [0|0] \"\" ECU1\n"
    " SG_ F : 32|32@1- (1,0) [0|0] \"\" ECU1\n"
    "\n"
    "BO_TX_BU_ 291 : HIL,ECU1;\n"
    "CM_ \"global \\\"quoted\\\" comment\";\n"
    "CM_ BU_ HIL \"the emulator\";\n"
    "CM_ BO_ 291 \"multi\n"
    "line\";\n"
    "CM_ SG_ 2565865982 BrakePedalPos \"SPN 521\";\n"
    "BA_DEF_ BO_  \"GenMsgCycleTime\" INT 0 65535;\n"
    "BA_DEF_ BO_ \"GenMsgSendType\" ENUM  \"Cyclic\",\"Event\",\"IfActive\";\n"
    "BA_DEF_ SG_ \"SPN\" INT 0 524287;\n"
    "BA_DEF_ \"BusType\" STRING ;\n"
    "BA_DEF_DEF_ \"GenMsgCycleTime\" 100;\n"
    "BA_DEF_DEF_ \"GenMsgSendType\" \"Cyclic\";\n"
    "BA_DEF_DEF_ \"SPN\" 0;\n"
    "BA_DEF_DEF_ \"BusType\" \"CAN\";\n"
    "BA_ \"GenMsgCycleTime\" BO_ 291 10;\n"
    "BA_ \"GenMsgSendType\" BO_ 291 1;\n"
    "BA_ \"SPN\" SG_ 2565865982 BrakePedalPos 521;\n"
    "BA_ \"BusType\" \"J1939\";\n"
    "SIG_GROUP_ 291 G 1 : Big F;\n"
    "VAL_ 2565865982 AbsActive 0 \"Passive\" 1 \"Active\" 2 \"Error\" 3 \"NA\" ;\n"
    "SIG_VALTYPE_ 291 F : 1;\n";

static dbc_db *parse(const char *text, dbc_error *err)
{
    memset(err, 0, sizeof *err);
    return dbc_parse_string(text, strlen(text), "t.dbc", err);
}

static dbc_db *parse_strict(const char *text, dbc_error *err)
{
    memset(err, 0, sizeof *err);
    return dbc_parse_string_ex(text, strlen(text), "t.dbc", DBC_PARSE_STRICT, err);
}

/* The index of the first warning containing `what`, -1 if none. */
static long warning_with(const dbc_db *db, const char *what)
{
    for (size_t i = 0; i < db->n_warnings; i++) {
        if (strstr(db->warnings[i], what)) {
            return (long)i;
        }
    }
    return -1;
}

static void test_sample(void **state)
{
    (void)state;
    dbc_error err = {0};
    dbc_db *db = parse(k_sample, &err);
    if (!db) {
        fail_msg("%s", err.text);
        return;
    }
    assert_string_equal(db->version, "1.2");
    assert_int_equal(db->n_nodes, 3);
    assert_string_equal(db->nodes[1].comment, "the emulator");
    assert_string_equal(db->comment, "global \"quoted\" comment");
    assert_int_equal(db->n_value_tables, 1);
    assert_int_equal(db->value_tables[0].n_values, 2);
    assert_int_equal(db->n_messages, 2);

    const dbc_message *ebc1 = dbc_find_message(db, "EBC1");
    assert_non_null(ebc1);
    assert_true(ebc1->extended);
    assert_int_equal(ebc1->id, 0x18F001FEu);
    assert_ptr_equal(dbc_find_message_by_id(db, 0x18F001FEu, true), ebc1);
    assert_null(dbc_find_message_by_id(db, 0x18F001FEu, false));
    assert_int_equal(ebc1->cycle_time_ms, 100); /* BA_DEF_DEF_ default */
    assert_string_equal(ebc1->send_type, "Cyclic");
    const dbc_signal *bpp = dbc_find_signal(ebc1, "BrakePedalPos");
    assert_non_null(bpp);
    assert_int_equal(bpp->start_bit, 8);
    assert_int_equal(bpp->length_bits, 8);
    assert_int_equal(bpp->byte_order, DBC_INTEL);
    assert_false(bpp->is_signed);
    assert_true(bpp->factor == 0.4);
    assert_true(bpp->max == 100.0);
    assert_string_equal(bpp->unit, "%");
    assert_int_equal(bpp->n_receivers, 2);
    assert_string_equal(bpp->receivers[1], "ECU1");
    assert_string_equal(bpp->comment, "SPN 521");
    const dbc_attr_value *spn = dbc_attr_get(db, bpp->attrs, bpp->n_attrs, "SPN");
    assert_non_null(spn);
    assert_true(spn->number == 521.0);
    const dbc_signal *abs = dbc_find_signal(ebc1, "AbsActive");
    assert_string_equal(dbc_value_text(abs, 2), "Error");
    assert_null(dbc_value_text(abs, 7));

    const dbc_message *m = dbc_find_message_by_id(db, 291, false);
    assert_non_null(m);
    assert_string_equal(m->name, "Moto");
    assert_false(m->extended);
    assert_int_equal(m->cycle_time_ms, 10);
    assert_string_equal(m->send_type, "Event");
    assert_string_equal(m->comment, "multi\nline");
    const dbc_signal *big = dbc_find_signal(m, "Big");
    assert_int_equal(big->byte_order, DBC_MOTOROLA);
    assert_true(big->is_signed);
    assert_true(big->offset == -5.0);
    assert_int_equal(big->bytes_needed, 2);
    assert_int_equal(m->mux_index, 1);
    assert_int_equal(dbc_find_signal(m, "A")->mux_role, DBC_MUX_MULTIPLEXED);
    assert_int_equal(dbc_find_signal(m, "B")->mux_value, 1);
    assert_int_equal(dbc_find_signal(m, "F")->value_type, DBC_FLOAT32);
    const dbc_attr_value *bt = dbc_attr_get(db, db->attrs, db->n_attrs, "BusType");
    assert_string_equal(bt->string, "J1939");
    assert_int_equal(db->n_warnings, 0);
    dbc_free(db);
}

static void test_unknown_keywords_skipped(void **state)
{
    (void)state;
    dbc_error err = {0};
    dbc_db *db = parse("BO_ 1 A: 1 X\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\n"
                       "FOO_BAR 1 2 3 \"x;y\" ;\n"
                       "EV_ E: 0 [0|1] \"\" 0 1 DUMMY_NODE_VECTOR0 X;\n"
                       "BO_ 2 B: 1 X\n",
                       &err);
    if (!db) {
        fail_msg("%s", err.text);
        return;
    }
    assert_int_equal(db->n_messages, 2);
    assert_int_equal(db->n_warnings, 1);
    assert_non_null(strstr(db->warnings[0], "t.dbc:3:1: unknown keyword 'FOO_BAR'"));
    dbc_free(db);
}

/* Each bad input must give, with DBC_PARSE_STRICT, NULL and an error naming
 * line:column and the expectation; without it, a database and the same text
 * as a warning (the statement skipped). */
typedef struct bad_case {
    const char *text;
    const char *where_what; /* substring of err.text */
} bad_case;

static const bad_case k_bad[] = {
    {"BO_ 1 A: 8 X\n SG_ S : 0|8@1+ (1,0 [0|0] \"\" X\n", "t.dbc:2:22: expected ')' after offset"},
    {"BO_ 1 A: 8 X\n SG_ S : 0 8@1+ (1,0) [0|0] \"\" X\n", "t.dbc:2:12: expected '|' between start bit and length"},
    {"BO_ 1 A: 8 X\n SG_ S : 0|8@2+ (1,0) [0|0] \"\" X\n",
     "t.dbc:2:14: byte order (0 = Motorola, 1 = Intel) is too large"},
    {"BO_ 1 A: 8 X\n SG_ S : 0|8@1* (1,0) [0|0] \"\" X\n", "expected '+' (unsigned) or '-' (signed)"},
    {"BO_ 1 A: 8 X\n SG_ S : 0|8@1+ (1e999,0) [0|0] \"\" X\n",
     "t.dbc:2:18: factor '1e999' is out of the range of a double"},
    {"BO_ 1 A: 8 X\n SG_ S : 0|8@1+ (1,0) [0|0] \"unit X\n", "t.dbc:2:29: unit: string opened here is not closed"},
    {"BO_ 99999999999 A: 8 X\n", "t.dbc:1:5: message ID is too large"},
    {"BO_ 2147483648 A: 8 X\nBO_ 3758096384 B: 8 X\n", "t.dbc:2:5: message ID 3758096384 is not valid"},
    {"BO_ 2048 A: 8 X\n", "t.dbc:1:5: message ID 2048 (0x800) is above 0x7FF without bit 31 set"},
    {"BO_ 1 A: 65 X\n", "message length (bytes) is too large (at most 64)"},
    {"BO_ 1 A: 8 X\nBO_ 1 B: 8 X\n", "t.dbc:2:5: message 'B' has the same ID as message 'A' (line 1); both are kept"},
    {" SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\n", "t.dbc:1:5: SG_ outside a message"},
    {"BO_ 1 A: 8 X\n SG_ S m1 : 0|8@1+ (1,0) [0|0] \"\" X\n",
     "t.dbc:2:1: signal 'S' of message 'A' is marked m1 but the message has no multiplexor"},
    {"BO_ 1 A: 8 X\n SG_ 2nd : 0|8@1+ (1,0) [0|0] \"\" X\n", "t.dbc:2:6: signal name '2nd' starts with a digit"},
    {"BO_ 1 A: 8 X\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\nCM_ SG_ 1 \"c\";\n",
     "t.dbc:3:9: CM_ SG_ for message ID 1 names no signal"},
    {"BO_ 1 A: 8 X\n SG_ S : 0|16@1+ (1,0) [0|0] \"\" X\nSIG_VALTYPE_ 1 S : 1;\n",
     "t.dbc:3:20: signal 'S' is 16 bits long; a float (SIG_VALTYPE_ 1) signal must be 32 bits"},
    {"BA_DEF_ BO_ \"X\" WEIRD 0 1;\n", "t.dbc:1:17: attribute 'X': unknown type 'WEIRD'"},
    {"BA_DEF_ BO_ \"X\" ENUM \"a\",\"b\";\nBO_ 1 A: 8 X\nBA_ \"X\" BO_ 1 5;\n", "enum index 5 is not valid (0..1)"},
    {"@@@\n", "t.dbc:1:1: expected a keyword"},
    {"BO_ 1 A 8 X\n", "t.dbc:1:9: expected ':' after the message name, found '8'"},
    {"VERSION 1\n", "t.dbc:1:9: expected VERSION text (a \"quoted string\"), found '1'"},
    {"BO_ 1 A: 8 X\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\nVAL_ 1 S 0 \"a\" 1 ;\n",
     "t.dbc:3:18: expected value description"},
};

static void test_bad_inputs(void **state)
{
    (void)state;
    for (size_t i = 0; i < sizeof k_bad / sizeof k_bad[0]; i++) {
        dbc_error err = {0};
        dbc_db *db = parse_strict(k_bad[i].text, &err);
        if (db) {
            dbc_free(db);
            fail_msg("case %zu parsed with DBC_PARSE_STRICT but should fail: %s", i, k_bad[i].text);
        }
        if (!strstr(err.text, k_bad[i].where_what)) {
            fail_msg("case %zu: error\n  '%s'\nlacks\n  '%s'", i, err.text, k_bad[i].where_what);
        }
        assert_true(err.line > 0);
        db = parse(k_bad[i].text, &err);
        if (!db) {
            fail_msg("case %zu: tolerant parse failed: %s", i, err.text);
            return;
        }
        if (warning_with(db, k_bad[i].where_what) < 0) {
            fail_msg("case %zu: no warning with '%s' (%zu warnings, first '%s')", i, k_bad[i].where_what,
                     db->n_warnings, db->n_warnings ? db->warnings[0] : "");
        }
        dbc_free(db);
    }
}

static void test_truncations_never_crash(void **state)
{
    (void)state;
    /* Every prefix of the sample either parses or fails with a located error. */
    size_t n = strlen(k_sample);
    for (size_t k = 0; k <= n; k++) {
        dbc_error err = {0};
        memset(&err, 0, sizeof err);
        dbc_db *db = dbc_parse_string(k_sample, k, "t.dbc", &err);
        if (db) {
            dbc_free(db);
        } else {
            assert_non_null(strstr(err.text, "t.dbc:"));
            assert_true(err.line >= 1);
        }
    }
}

static void test_garbage_and_overlong(void **state)
{
    (void)state;
    dbc_error err = {0};
    /* binary garbage */
    char bin[256];
    for (int i = 0; i < 256; i++) {
        bin[i] = (char)(i * 37 + 11);
    }
    bin[0] = 'x'; /* no NUL byte: it is read as text, every line a warning */
    for (int i = 1; i < 256; i++) {
        bin[i] = bin[i] ? bin[i] : ' ';
    }
    dbc_db *gdb = dbc_parse_string(bin, sizeof bin, "g.dbc", &err);
    assert_non_null(gdb);
    assert_int_equal(gdb->n_messages, 0);
    assert_true(gdb->n_warnings > 0);
    assert_non_null(strstr(gdb->warnings[0], "g.dbc:1:"));
    dbc_free(gdb);
    assert_null(dbc_parse_string_ex(bin, sizeof bin, "g.dbc", DBC_PARSE_STRICT, &err));
    assert_non_null(strstr(err.text, "g.dbc:1:"));
    /* NUL bytes: not a text file, an error even without strict */
    assert_null(dbc_parse_string("BO_ 1 A: 8 X\n\0\0", 15, "n.dbc", &err));
    assert_non_null(strstr(err.text, "n.dbc:2:1: NUL byte: this is not a DBC text file"));
    /* overlong identifier */
    size_t big = DBC_MAX_NAME_LEN + 10;
    char *s = malloc(big + 32);
    assert_non_null(s);
    memcpy(s, "BO_ 1 ", 6);
    memset(s + 6, 'a', big);
    strcpy(s + 6 + big, ": 8 X\n");
    assert_null(dbc_parse_string_ex(s, strlen(s), "l.dbc", DBC_PARSE_STRICT, &err));
    assert_non_null(strstr(err.text, "message name is 1034 characters long; at most 1024"));
    /* overlong number */
    memset(s, '1', big);
    memcpy(s, "BO_ 1 A: 8 X\n SG_ S : 0|8@1+ (", 30);
    s[big] = '\0';
    assert_null(dbc_parse_string_ex(s, strlen(s), "l.dbc", DBC_PARSE_STRICT, &err));
    assert_non_null(strstr(err.text, "number longer than"));
    free(s);
    /* empty input is an empty database */
    dbc_db *db = dbc_parse_string("", 0, NULL, &err);
    assert_non_null(db);
    assert_int_equal(db->n_messages, 0);
    dbc_free(db);
    /* missing file */
    assert_null(dbc_parse_file("/nonexistent/x.dbc", &err));
    assert_non_null(strstr(err.text, "/nonexistent/x.dbc"));
    assert_non_null(strstr(err.text, "cannot open"));
}

static void test_dangling_refs_are_warnings(void **state)
{
    (void)state;
    dbc_error err = {0};
    dbc_db *db = parse("BO_ 1 A: 8 X\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\n"
                       "CM_ SG_ 7 S \"nope\";\nCM_ SG_ 1 Q \"nope\";\nVAL_ 9 S 1 \"x\";\n",
                       &err);
    if (!db) {
        fail_msg("%s", err.text);
        return;
    }
    assert_int_equal(db->n_warnings, 3);
    assert_non_null(strstr(db->warnings[0], "t.dbc:3:9: CM_ SG_ refers to message ID 7"));
    assert_non_null(strstr(db->warnings[1], "signal 'Q', which message 'A' does not have"));
    dbc_free(db);
}

/* Signals the codec cannot represent are skipped with a located warning; the
 * rest of the file loads (real-world files have 1600-bit text fields). */
static void test_skipped_signals(void **state)
{
    (void)state;
    dbc_error err;
    dbc_db *db = parse("BO_ 1 A: 8 X\n"
                       " SG_ L65 : 0|65@1+ (1,0) [0|0] \"\" X\n"
                       " SG_ L0 : 0|0@1+ (1,0) [0|0] \"\" X\n"
                       " SG_ Past : 510|8@1+ (1,0) [0|0] \"\" X\n"
                       " SG_ PastM : 505|12@0+ (1,0) [0|0] \"\" X\n"
                       " SG_ F0 : 0|8@1+ (0,0) [0|0] \"\" X\n"
                       " SG_ Ok : 0|8@1+ (1,0) [0|4.4E+481] \"\" X\n"
                       " SG_ Ok : 8|8@1+ (1,0) [0|0] \"\" X\n"
                       " SG_ Wide : 56|16@1+ (1,0) [0|0] \"\" X\n",
                       &err);
    if (!db) {
        fail_msg("%s", err.text);
        return;
    }
    const char *want[] = {
        "t.dbc:2:6: signal 'L65' of message 'A': length 65 is not supported (1..64 bits); signal skipped",
        "t.dbc:3:6: signal 'L0' of message 'A': length 0 is not supported",
        "t.dbc:4:6: signal 'Past' of message 'A': start bit 510 with length 8 (Intel) runs past byte 63",
        "t.dbc:5:6: signal 'PastM' of message 'A': start bit 505 with length 12 (Motorola) runs past byte 63",
        "t.dbc:6:6: signal 'F0' of message 'A': factor 0 cannot be inverted",
        "t.dbc:7:27: maximum '4.4E+481' is out of the range of a double; taken as +inf",
        "t.dbc:8:6: message 'A' already has a signal 'Ok'; this second definition is skipped",
        "t.dbc:9:6: signal 'Wide' reaches byte 8 but message 'A' is 8 bytes long",
    };
    assert_int_equal(db->n_warnings, sizeof want / sizeof want[0]);
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++) {
        if (!strstr(db->warnings[i], want[i])) {
            fail_msg("warning %zu\n  '%s'\nlacks\n  '%s'", i, db->warnings[i], want[i]);
        }
    }
    const dbc_message *m = dbc_find_message(db, "A");
    assert_int_equal(m->n_signals, 2);
    assert_int_equal(m->signals[0].start_bit, 0); /* the first 'Ok' is kept */
    assert_true(m->signals[0].max > 1e308);
    dbc_free(db);
}

/* The constructs of real files the parser must load (issue 13), each with
 * what canmatrix reads from it. */
static void test_field_constructs(void **state)
{
    (void)state;
    dbc_error err;
    dbc_db *db = parse("BU_:\n  ECU1 ECU2\n  3rdParty\n"
                       "BO_ 3221225472 VECTOR__INDEPENDENT_SIG_MSG: 0 Vector__XXX\n"
                       " SG_ Free : 0|8@1+ (1,0) [0|0] \"\" Vector__XXX\n"
                       "BO_ 256 Two: 8 ECU1\n"
                       " SG_ S1 M : 0|4@1+ (1,0) [0|0] \"\" ECU2\n"
                       " SG_ S2 M : 4|4@1+ (1,0) [0|0] \"\" ECU2\n"
                       " SG_ A m1 : 8|8@1+ (1,0) [0|0] \"\" ECU2\n"
                       " SG_ B m2 : 8|8@1+ (1,0) [0|0] \"\" ECU2\n"
                       "BO_ 418381566 NoBit31: 8 ECU1\n"
                       " SG_ 1stSig : 0|8@1+ (1,0) [0|0] \"\" ECU2\n"
                       "BO_ 2147484160 Ext: 8 ECU1\n"
                       " SG_ Sw M : 0|8@1+ (1,0) [0|0] \"\" ECU2\n"
                       " SG_ Sub m3M : 8|8@1+ (1,0) [0|0] \"\" ECU2\n"
                       " SG_ Leaf m7 : 16|8@1+ (1,0) [0|0] \"\" ECU2\n"
                       "BO_ 300 Dup: 8 ECU1\n"
                       " SG_ D1 : 0|8@1+ (1,0) [0|0] \"\" ECU2\n"
                       "BO_ 300 Dup2: 8 ECU1\n"
                       " SG_ D2 : 0|8@1+ (1,0) [0|0] \"\" ECU2\n"
                       "BA_DEF_ BO_ \"GenMsgSendType\" ENUM \"Cyclic\",\"Event\";\n"
                       "BA_DEF_DEF_ \"GenMsgSendType\" \"\";\n"
                       "CM_ SG_ 3221225472 Free \"free signal\";\n"
                       "CM_ SG_ 300 D1 \"first\";\n"
                       "CM_ SG_ 300 D2 \"second\";\n"
                       "CM_ BO_ 418381566 \"no bit 31\";\n"
                       "SG_MUL_VAL_ 2147484160 Sub Sw 3-3;\n"
                       "SG_MUL_VAL_ 2147484160 Leaf Sub 7-7, 9-12;\n",
                       &err);
    if (!db) {
        fail_msg("%s", err.text);
        return;
    }
    for (size_t i = 0; i < db->n_warnings; i++) {
        printf("  warning: %s\n", db->warnings[i]);
    }
    assert_int_equal(db->n_nodes, 3);
    assert_string_equal(db->nodes[2].name, "3rdParty");
    assert_int_equal(db->n_messages, 5); /* the pseudo-message is not a frame */
    assert_null(dbc_find_message(db, "VECTOR__INDEPENDENT_SIG_MSG"));
    const dbc_message *two = dbc_find_message(db, "Two");
    assert_int_equal(two->mux_index, 1);
    assert_true(two->signals[0].is_switch);
    assert_int_equal(dbc_find_signal(two, "B")->mux_switch, 1); /* no SG_MUL_VAL_: the last M, as canmatrix */
    assert_true(warning_with(db, "message 'Two' has 2 multiplexors (M) and no SG_MUL_VAL_ for signal 'A'") >= 0);
    const dbc_message *nb = dbc_find_message_by_id(db, 0x18EFFEFEu, true);
    assert_non_null(nb);
    assert_string_equal(nb->name, "NoBit31");
    assert_string_equal(nb->comment, "no bit 31");
    assert_non_null(dbc_find_signal(nb, "1stSig"));
    assert_true(warning_with(db, "t.dbc:11:5: message ID 418381566 (0x18EFFEFE) is above 0x7FF without bit 31") >= 0);
    assert_true(warning_with(db, "signal name '1stSig' starts with a digit") >= 0);
    const dbc_message *ext = dbc_find_message(db, "Ext");
    const dbc_signal *sub = dbc_find_signal(ext, "Sub"), *leaf = dbc_find_signal(ext, "Leaf");
    assert_true(sub->is_switch);
    assert_int_equal(sub->mux_role, DBC_MUX_MULTIPLEXED);
    assert_int_equal(leaf->mux_switch, 1);
    assert_int_equal(leaf->n_mux_ranges, 2);
    assert_int_equal(leaf->mux_ranges[1].lo, 9);
    assert_int_equal(leaf->mux_ranges[1].hi, 12);
    /* reused ID: both kept, decoding finds the first, comments go by signal */
    assert_string_equal(dbc_find_message_by_id(db, 300, false)->name, "Dup");
    assert_string_equal(dbc_find_signal(dbc_find_message(db, "Dup"), "D1")->comment, "first");
    assert_string_equal(dbc_find_signal(dbc_find_message(db, "Dup2"), "D2")->comment, "second");
    /* ENUM default "" is no value */
    const dbc_attr_value *st = dbc_attr_get(db, two->attrs, two->n_attrs, "GenMsgSendType");
    assert_non_null(st);
    assert_string_equal(st->string, "");
    assert_string_equal(two->send_type, "");
    assert_int_equal(warning_with(db, "GenMsgSendType"), -1);
    assert_int_equal(warning_with(db, "Free"), -1); /* the pseudo-message is valid DBC */
    dbc_free(db);
}

/* A BO_ line that cannot be read drops its message and its signals (one
 * warning, not one per SG_); the messages after it load. */
static void test_bad_message_skipped(void **state)
{
    (void)state;
    dbc_error err;
    dbc_db *db = parse("BO_ 1 A: 8 X\n SG_ S : 0|8@1+ (1,0) [0|0] \"\" X\n"
                       "BO_ 2 B 8 X\n SG_ T : 0|8@1+ (1,0) [0|0] \"\" X\n SG_ U : 8|8@1+ (1,0) [0|0] \"\" X\n"
                       "BO_ 3 C: 8 X\n SG_ V : 0|8@1+ (1,0) [0|0] \"\" X\n SG_ W : 8|8@1+ (1,0 [0|0] \"\" X\n"
                       " SG_ Y : 16|8@1+ (1,0) [0|0] \"\" X\n",
                       &err);
    if (!db) {
        fail_msg("%s", err.text);
        return;
    }
    assert_int_equal(db->n_messages, 2);
    assert_string_equal(db->messages[1].name, "C");
    assert_int_equal(db->messages[1].n_signals, 2); /* V and Y; W skipped */
    assert_int_equal(db->n_warnings, 3);
    assert_non_null(
        strstr(db->warnings[0], "t.dbc:3:9: expected ':' after the message name, found '8'; message skipped"));
    for (size_t i = 0; i < db->n_warnings; i++) {
        printf("  warning: %s\n", db->warnings[i]);
    }
    assert_non_null(strstr(db->warnings[1], "t.dbc:8:22: expected ')' after offset, found '['; signal skipped"));
    assert_non_null(strstr(db->warnings[2], "t.dbc: 2 SG_ lines under dropped messages skipped"));
    dbc_free(db);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sample),
        cmocka_unit_test(test_unknown_keywords_skipped),
        cmocka_unit_test(test_bad_inputs),
        cmocka_unit_test(test_truncations_never_crash),
        cmocka_unit_test(test_garbage_and_overlong),
        cmocka_unit_test(test_dangling_refs_are_warnings),
        cmocka_unit_test(test_skipped_signals),
        cmocka_unit_test(test_field_constructs),
        cmocka_unit_test(test_bad_message_skipped),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
