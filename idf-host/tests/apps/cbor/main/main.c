/* TinyCBOR subset: encodings printed as hex (compared with minicbor's by the test), and a
 * parser dump of the CBOR given as hex on stdin. */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "cbor.h"

static void hex(const char *name, const uint8_t *buf, size_t n) {
    printf("%s:", name);
    for (size_t i = 0; i < n; i++) printf("%02x", buf[i]);
    printf("\n");
}

static void encodings(void) {
    uint8_t buf[128];
    CborEncoder e, a, m;

    cbor_encoder_init(&e, buf, sizeof buf, 0);
    cbor_encoder_create_array(&e, &a, 2);
    cbor_encode_float(&a, 123.5f);
    cbor_encode_float(&a, -42.25f);
    cbor_encoder_close_container(&e, &a);
    hex("wheels", buf, cbor_encoder_get_buffer_size(&e, buf));

    const uint64_t uints[] = {0, 23, 24, 255, 256, 65535, 65536, 4294967295ull, 4294967296ull, UINT64_MAX};
    cbor_encoder_init(&e, buf, sizeof buf, 0);
    cbor_encoder_create_array(&e, &a, 10);
    for (int i = 0; i < 10; i++) cbor_encode_uint(&a, uints[i]);
    cbor_encoder_close_container(&e, &a);
    hex("uints", buf, cbor_encoder_get_buffer_size(&e, buf));

    const int64_t ints[] = {-1, -24, -25, -256, -257, -65537, INT64_MIN, 7};
    cbor_encoder_init(&e, buf, sizeof buf, 0);
    cbor_encoder_create_array(&e, &a, 8);
    for (int i = 0; i < 8; i++) cbor_encode_int(&a, ints[i]);
    cbor_encoder_close_container(&e, &a);
    hex("ints", buf, cbor_encoder_get_buffer_size(&e, buf));

    cbor_encoder_init(&e, buf, sizeof buf, 0);
    cbor_encoder_create_map(&e, &m, 3);
    cbor_encode_text_stringz(&m, "x");
    cbor_encode_double(&m, 1.5);
    cbor_encode_text_stringz(&m, "ok");
    cbor_encode_boolean(&m, true);
    cbor_encode_text_stringz(&m, "no");
    cbor_encode_boolean(&m, false);
    cbor_encoder_close_container(&e, &m);
    hex("map", buf, cbor_encoder_get_buffer_size(&e, buf));

    cbor_encoder_init(&e, buf, sizeof buf, 0);
    cbor_encoder_create_array(&e, &a, CborIndefiniteLength);
    cbor_encode_null(&a);
    cbor_encode_undefined(&a);
    const uint8_t bytes[] = {1, 2, 3};
    cbor_encode_byte_string(&a, bytes, 3);
    cbor_encode_text_stringz(&a, "");
    uint16_t one = 0x3c00;
    cbor_encode_half_float(&a, &one);
    cbor_encode_tag(&a, 1);
    cbor_encode_uint(&a, 1700000000);
    cbor_encoder_close_container(&e, &a);
    hex("indefinite", buf, cbor_encoder_get_buffer_size(&e, buf));

    char text[40];
    memset(text, 'a', 30);
    text[30] = '\0';
    cbor_encoder_init(&e, buf, sizeof buf, 0);
    cbor_encode_text_stringz(&e, text);
    hex("text30", buf, cbor_encoder_get_buffer_size(&e, buf));

    cbor_encoder_init(&e, buf, 4, 0);
    cbor_encoder_create_array(&e, &a, 1);
    cbor_encode_float(&a, 1.0f);
    CborError err = cbor_encoder_close_container(&e, &a);
    printf("overflow: %s, %u more bytes needed\n", err == CborErrorOutOfMemory ? "out of memory" : "?",
           (unsigned)cbor_encoder_get_extra_bytes_needed(&e));

    cbor_encoder_init(&e, buf, sizeof buf, 0);
    cbor_encoder_create_array(&e, &a, 2);
    cbor_encode_uint(&a, 1);
    err = cbor_encoder_close_container(&e, &a);
    printf("too few: %s\n", err == CborErrorTooFewItems ? "CborErrorTooFewItems" : cbor_error_string(err));
}

static int dump(CborValue *it);

static int dump_container(CborValue *it, char open, char close) {
    CborValue inner;
    if (cbor_value_enter_container(it, &inner)) return 1;
    printf("%c", open);
    bool first = true, key = true;
    while (!cbor_value_at_end(&inner)) {
        if (!first) printf(open == '{' && !key ? ":" : ",");
        first = false;
        if (dump(&inner)) return 1;
        if (open == '{') key = !key;
    }
    printf("%c", close);
    return cbor_value_leave_container(it, &inner) != CborNoError;
}

static int dump(CborValue *it) {
    switch (cbor_value_get_type(it)) {
    case CborIntegerType: {
        int64_t v;
        cbor_value_get_int64_checked(it, &v);
        printf("%" PRId64, v);
        break;
    }
    case CborFloatType: {
        float f;
        cbor_value_get_float(it, &f);
        printf("%gf", f);
        break;
    }
    case CborDoubleType: {
        double d;
        cbor_value_get_double(it, &d);
        printf("%g", d);
        break;
    }
    case CborHalfFloatType: {
        float f;
        cbor_value_get_half_float_as_float(it, &f);
        printf("%gh", f);
        break;
    }
    case CborBooleanType: {
        bool b;
        cbor_value_get_boolean(it, &b);
        printf(b ? "true" : "false");
        break;
    }
    case CborNullType: printf("null"); break;
    case CborUndefinedType: printf("undefined"); break;
    case CborTextStringType: {
        char s[64];
        size_t n = sizeof s;
        if (cbor_value_copy_text_string(it, s, &n, it)) return 1;
        printf("\"%s\"", s);
        return 0;
    }
    case CborByteStringType: {
        uint8_t b[64];
        size_t n = sizeof b;
        if (cbor_value_copy_byte_string(it, b, &n, it)) return 1;
        printf("h'");
        for (size_t i = 0; i < n; i++) printf("%02x", b[i]);
        printf("'");
        return 0;
    }
    case CborTagType: {
        CborTag tag;
        cbor_value_get_tag(it, &tag);
        printf("%" PRIu64 "(", tag);
        if (cbor_value_advance(it) || dump(it)) return 1;
        printf(")");
        return 0;
    }
    case CborArrayType: return dump_container(it, '[', ']');
    case CborMapType: return dump_container(it, '{', '}');
    default: return 1;
    }
    return cbor_value_advance(it) != CborNoError;
}

static void parse_stdin(void) {
    char line[4096];
    while (fgets(line, sizeof line, stdin)) {
        uint8_t bytes[2048];
        size_t n = 0;
        for (char *p = line; p[0] && p[1] && p[0] != '\n' && n < sizeof bytes; p += 2) {
            char pair[3] = {p[0], p[1], 0};
            bytes[n++] = (uint8_t)strtoul(pair, NULL, 16);
        }
        CborParser parser;
        CborValue it;
        CborError err = cbor_parser_init(bytes, n, 0, &parser, &it);
        printf("parsed:");
        if (err || dump(&it)) printf(" error");
        if (!err && cbor_value_is_map(&it) == false && cbor_value_at_end(&it)) printf(" end");
        CborValue found;
        cbor_parser_init(bytes, n, 0, &parser, &it);
        if (cbor_value_is_map(&it) && cbor_value_map_find_value(&it, "b", &found) == CborNoError && cbor_value_is_valid(&found)) {
            printf(" b=");
            dump(&found);
        }
        printf("\n");
        fflush(stdout);
    }
}

void app_main(void) {
    encodings();
    parse_stdin();
    printf("done\n");
}
