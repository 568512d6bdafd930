/* A TinyCBOR-compatible CBOR parser subset (cborparser.c's API: RFC 8949 heads, strings,
 * containers, tags, simple values and floats; the error strings), written for the host build; the
 * encoder is cbor_encoder.c. */
#include <stdlib.h>
#include <string.h>
#include "cbor.h"

#define MAX_NESTING 1024
#define ITER_UNKNOWN_LENGTH 0x01 /* the iterator walks an indefinite-length container */

struct head {
    uint8_t major; /* 0..7 */
    uint8_t info;  /* additional information, 0..31 */
    uint64_t value;
    const uint8_t *next; /* first byte after the head */
};

static CborError read_head(const uint8_t *p, const uint8_t *end, struct head *h) {
    if (p >= end) return CborErrorUnexpectedEOF;
    h->major = p[0] >> 5;
    h->info = p[0] & 0x1f;
    p++;
    if (h->info < 24 || h->info == 31) {
        h->value = h->info == 31 ? 0 : h->info;
    } else if (h->info <= 27) {
        size_t n = (size_t)1 << (h->info - 24);
        if ((size_t)(end - p) < n) return CborErrorUnexpectedEOF;
        h->value = 0;
        for (size_t i = 0; i < n; i++) h->value = (h->value << 8) | p[i];
        p += n;
    } else {
        return CborErrorIllegalNumber;
    }
    if (h->info == 31 && (h->major == 0 || h->major == 1 || h->major == 6)) return CborErrorIllegalNumber;
    h->next = p;
    return CborNoError;
}

static CborError skip_item(const uint8_t *p, const uint8_t *end, const uint8_t **next, int depth);

static CborError skip_string(const struct head *h, const uint8_t *end, const uint8_t **next) {
    if (h->info != 31) {
        if ((uint64_t)(end - h->next) < h->value) return CborErrorUnexpectedEOF;
        *next = h->next + h->value;
        return CborNoError;
    }
    const uint8_t *p = h->next;
    for (;;) {
        if (p >= end) return CborErrorUnexpectedEOF;
        if (*p == 0xff) {
            *next = p + 1;
            return CborNoError;
        }
        struct head chunk;
        CborError err = read_head(p, end, &chunk);
        if (err) return err;
        if (chunk.major != h->major || chunk.info == 31) return CborErrorIllegalType;
        if ((uint64_t)(end - chunk.next) < chunk.value) return CborErrorUnexpectedEOF;
        p = chunk.next + chunk.value;
    }
}

static CborError skip_item(const uint8_t *p, const uint8_t *end, const uint8_t **next, int depth) {
    if (depth > MAX_NESTING) return CborErrorNestingTooDeep;
    struct head h;
    CborError err = read_head(p, end, &h);
    if (err) return err;
    switch (h.major) {
    case 2:
    case 3: return skip_string(&h, end, next);
    case 4:
    case 5: {
        const uint8_t *q = h.next;
        if (h.info == 31) {
            for (;;) {
                if (q >= end) return CborErrorUnexpectedEOF;
                if (*q == 0xff) break;
                if ((err = skip_item(q, end, &q, depth + 1))) return err;
            }
            *next = q + 1;
            return CborNoError;
        }
        uint64_t items = h.major == 5 ? 2 * h.value : h.value;
        for (uint64_t i = 0; i < items; i++)
            if ((err = skip_item(q, end, &q, depth + 1))) return err;
        *next = q;
        return CborNoError;
    }
    case 6: return skip_item(h.next, end, next, depth + 1);
    case 7:
        if (h.info == 31) return CborErrorUnexpectedBreak;
        *next = h.next;
        return CborNoError;
    default: *next = h.next; return CborNoError;
    }
}

static CborError preparse(CborValue *it) {
    const uint8_t *end = it->parser->end;
    it->type = CborInvalidType;
    if (cbor_value_at_end(it)) return CborNoError;
    struct head h;
    CborError err = read_head(it->ptr, end, &h);
    if (err) return err;
    static const uint8_t major_types[] = {CborIntegerType, CborIntegerType, CborByteStringType, CborTextStringType,
                                          CborArrayType, CborMapType, CborTagType, CborSimpleType};
    uint8_t type = major_types[h.major];
    if (h.major == 7) {
        if (h.info == 31) return CborErrorUnexpectedBreak;
        if (h.info == 24 && h.value < 32) return CborErrorIllegalSimpleType;
        if (h.info >= 20 && h.info <= 23) type = h.info <= 21 ? CborBooleanType : (uint8_t)(0xe0 | h.info);
        else if (h.info >= 25 && h.info <= 27) type = (uint8_t)(0xe0 | h.info);
    }
    if ((type == CborByteStringType || type == CborTextStringType) && h.info != 31 &&
        (uint64_t)(end - h.next) < h.value)
        return CborErrorUnexpectedEOF;
    it->type = type;
    return CborNoError;
}

CborError cbor_parser_init(const uint8_t *buffer, size_t size, uint32_t flags, CborParser *parser, CborValue *it) {
    parser->end = buffer + size;
    parser->flags = flags;
    it->parser = parser;
    it->ptr = buffer;
    it->remaining = 1;
    it->extra = 0;
    it->flags = 0;
    return preparse(it);
}

bool cbor_value_at_end(const CborValue *it) {
    if (it->flags & ITER_UNKNOWN_LENGTH) return it->ptr >= it->parser->end || *it->ptr == 0xff;
    return it->remaining == 0;
}

const uint8_t *cbor_value_get_next_byte(const CborValue *it) { return it->ptr; }

/* Moves `it` to the item starting at `next`, counting the one just passed. */
static CborError step_to(CborValue *it, const uint8_t *next, bool counts) {
    it->ptr = next;
    if (counts && !(it->flags & ITER_UNKNOWN_LENGTH)) it->remaining--;
    return preparse(it);
}

CborError cbor_value_advance(CborValue *it) {
    if (cbor_value_at_end(it) || it->type == CborInvalidType) return CborErrorAdvancePastEOF;
    if (it->type == CborTagType) { /* a tag does not count: the tagged item follows */
        struct head h;
        CborError err = read_head(it->ptr, it->parser->end, &h);
        return err ? err : step_to(it, h.next, false);
    }
    const uint8_t *next;
    CborError err = skip_item(it->ptr, it->parser->end, &next, 0);
    return err ? err : step_to(it, next, true);
}

CborError cbor_value_advance_fixed(CborValue *it) { return cbor_value_advance(it); }

CborError cbor_value_validate_basic(const CborValue *it) {
    const uint8_t *next;
    return skip_item(it->ptr, it->parser->end, &next, 0);
}

bool cbor_value_is_container(const CborValue *it) { return it->type == CborArrayType || it->type == CborMapType; }

CborError cbor_value_enter_container(const CborValue *it, CborValue *recursed) {
    if (!cbor_value_is_container(it)) return CborErrorIllegalType;
    struct head h;
    CborError err = read_head(it->ptr, it->parser->end, &h);
    if (err) return err;
    *recursed = *it;
    recursed->ptr = h.next;
    if (h.info == 31) {
        recursed->flags = ITER_UNKNOWN_LENGTH;
        recursed->remaining = UINT32_MAX;
    } else {
        uint64_t items = it->type == CborMapType ? 2 * h.value : h.value;
        if (items >= UINT32_MAX) return CborErrorDataTooLarge;
        recursed->flags = 0;
        recursed->remaining = (uint32_t)items;
    }
    return preparse(recursed);
}

CborError cbor_value_leave_container(CborValue *it, const CborValue *recursed) {
    if (!cbor_value_at_end(recursed)) return CborErrorTooManyItems;
    const uint8_t *next = recursed->ptr;
    if (recursed->flags & ITER_UNKNOWN_LENGTH) {
        if (next >= recursed->parser->end) return CborErrorUnexpectedEOF;
        next++;
    }
    return step_to(it, next, true);
}

CborType cbor_value_get_type(const CborValue *value) { return (CborType)value->type; }

static CborError head_of(const CborValue *value, struct head *h) { return read_head(value->ptr, value->parser->end, h); }

bool cbor_value_is_length_known(const CborValue *value) { return (value->ptr[0] & 0x1f) != 31; }

static CborError container_length(const CborValue *value, CborType type, size_t *length) {
    if (value->type != type) return CborErrorIllegalType;
    struct head h;
    CborError err = head_of(value, &h);
    if (err) return err;
    if (h.info == 31) return CborErrorUnknownLength;
    *length = (size_t)h.value;
    return CborNoError;
}

CborError cbor_value_get_array_length(const CborValue *value, size_t *length) {
    return container_length(value, CborArrayType, length);
}
CborError cbor_value_get_map_length(const CborValue *value, size_t *length) {
    return container_length(value, CborMapType, length);
}

CborError cbor_value_get_raw_integer(const CborValue *value, uint64_t *result) {
    if (value->type != CborIntegerType) return CborErrorIllegalType;
    struct head h;
    CborError err = head_of(value, &h);
    if (!err) *result = h.value;
    return err;
}

CborError cbor_value_get_uint64(const CborValue *value, uint64_t *result) {
    if (!cbor_value_is_unsigned_integer(value)) return CborErrorIllegalType;
    return cbor_value_get_raw_integer(value, result);
}

CborError cbor_value_get_int64(const CborValue *value, int64_t *result) {
    uint64_t raw;
    CborError err = cbor_value_get_raw_integer(value, &raw);
    if (err) return err;
    *result = cbor_value_is_negative_integer(value) ? (int64_t)~raw : (int64_t)raw;
    return CborNoError;
}

CborError cbor_value_get_int(const CborValue *value, int *result) {
    int64_t v;
    CborError err = cbor_value_get_int64(value, &v);
    if (!err) *result = (int)v;
    return err;
}

CborError cbor_value_get_int64_checked(const CborValue *value, int64_t *result) {
    uint64_t raw;
    CborError err = cbor_value_get_raw_integer(value, &raw);
    if (err) return err;
    if (raw > (uint64_t)INT64_MAX) return CborErrorDataTooLarge;
    *result = cbor_value_is_negative_integer(value) ? -1 - (int64_t)raw : (int64_t)raw;
    return CborNoError;
}

CborError cbor_value_get_int_checked(const CborValue *value, int *result) {
    int64_t v;
    CborError err = cbor_value_get_int64_checked(value, &v);
    if (err) return err;
    if (v < INT32_MIN || v > INT32_MAX) return CborErrorDataTooLarge;
    *result = (int)v;
    return CborNoError;
}

CborError cbor_value_get_boolean(const CborValue *value, bool *result) {
    if (value->type != CborBooleanType) return CborErrorIllegalType;
    *result = value->ptr[0] == 0xf5;
    return CborNoError;
}

CborError cbor_value_get_simple_type(const CborValue *value, uint8_t *result) {
    if (value->type != CborSimpleType) return CborErrorIllegalType;
    struct head h;
    CborError err = head_of(value, &h);
    if (!err) *result = (uint8_t)h.value;
    return err;
}

CborError cbor_value_get_tag(const CborValue *value, CborTag *result) {
    if (value->type != CborTagType) return CborErrorIllegalType;
    struct head h;
    CborError err = head_of(value, &h);
    if (!err) *result = h.value;
    return err;
}

CborError cbor_value_get_half_float(const CborValue *value, void *result) {
    if (value->type != CborHalfFloatType) return CborErrorIllegalType;
    struct head h;
    CborError err = head_of(value, &h);
    if (err) return err;
    uint16_t v = (uint16_t)h.value;
    memcpy(result, &v, 2);
    return CborNoError;
}

CborError cbor_value_get_half_float_as_float(const CborValue *value, float *result) {
    uint16_t half;
    CborError err = cbor_value_get_half_float(value, &half);
    if (err) return err;
    int exponent = (half >> 10) & 0x1f;
    int mantissa = half & 0x3ff;
    float magnitude;
    if (exponent == 0) magnitude = (float)mantissa / 16777216.0f; /* 2^-24 */
    else if (exponent == 31) magnitude = mantissa == 0 ? __builtin_inff() : __builtin_nanf("");
    else {
        magnitude = (float)(mantissa + 1024);
        for (int e = exponent - 25; e > 0; e--) magnitude *= 2.0f;
        for (int e = exponent - 25; e < 0; e++) magnitude /= 2.0f;
    }
    *result = (half & 0x8000) ? -magnitude : magnitude;
    return CborNoError;
}

CborError cbor_value_get_float(const CborValue *value, float *result) {
    if (value->type != CborFloatType) return CborErrorIllegalType;
    struct head h;
    CborError err = head_of(value, &h);
    if (err) return err;
    uint32_t bits = (uint32_t)h.value;
    memcpy(result, &bits, 4);
    return CborNoError;
}

CborError cbor_value_get_double(const CborValue *value, double *result) {
    if (value->type != CborDoubleType) return CborErrorIllegalType;
    struct head h;
    CborError err = head_of(value, &h);
    if (err) return err;
    memcpy(result, &h.value, 8);
    return CborNoError;
}

static bool is_string(const CborValue *value) {
    return value->type == CborTextStringType || value->type == CborByteStringType;
}

CborError cbor_value_get_string_length(const CborValue *value, size_t *length) {
    if (!is_string(value)) return CborErrorIllegalType;
    struct head h;
    CborError err = head_of(value, &h);
    if (err) return err;
    if (h.info == 31) return CborErrorUnknownLength;
    *length = (size_t)h.value;
    return CborNoError;
}

/* Visits the string's chunks (one for a definite-length string); returns the total length. */
static CborError walk_string(const CborValue *value, uint8_t *out, size_t *total, const uint8_t **after) {
    if (!is_string(value)) return CborErrorIllegalType;
    const uint8_t *end = value->parser->end;
    struct head h;
    CborError err = head_of(value, &h);
    if (err) return err;
    size_t n = 0;
    if (h.info != 31) {
        if (out) memcpy(out, h.next, (size_t)h.value);
        *total = (size_t)h.value;
        *after = h.next + h.value;
        return CborNoError;
    }
    const uint8_t *p = h.next;
    for (;;) {
        if (p >= end) return CborErrorUnexpectedEOF;
        if (*p == 0xff) break;
        struct head chunk;
        if ((err = read_head(p, end, &chunk))) return err;
        if (chunk.major != h.major || chunk.info == 31) return CborErrorIllegalType;
        if ((uint64_t)(end - chunk.next) < chunk.value) return CborErrorUnexpectedEOF;
        if (out) memcpy(out + n, chunk.next, (size_t)chunk.value);
        n += (size_t)chunk.value;
        p = chunk.next + chunk.value;
    }
    *total = n;
    *after = p + 1;
    return CborNoError;
}

CborError cbor_value_calculate_string_length(const CborValue *value, size_t *length) {
    const uint8_t *after;
    return walk_string(value, NULL, length, &after);
}

static CborError copy_string(const CborValue *value, uint8_t *buffer, size_t *buflen, CborValue *next, bool text) {
    size_t total;
    const uint8_t *after;
    CborError err = walk_string(value, NULL, &total, &after);
    if (err) return err;
    if (buffer) {
        if (total + (text ? 1 : 0) > *buflen) {
            *buflen = total;
            return CborErrorOutOfMemory;
        }
        walk_string(value, buffer, &total, &after);
        if (text) buffer[total] = '\0';
    }
    *buflen = total;
    if (next) {
        *next = *value;
        return step_to(next, after, true);
    }
    return CborNoError;
}

CborError cbor_value_copy_text_string(const CborValue *value, char *buffer, size_t *buflen, CborValue *next) {
    if (value->type != CborTextStringType) return CborErrorIllegalType;
    return copy_string(value, (uint8_t *)buffer, buflen, next, true);
}

CborError cbor_value_copy_byte_string(const CborValue *value, uint8_t *buffer, size_t *buflen, CborValue *next) {
    if (value->type != CborByteStringType) return CborErrorIllegalType;
    return copy_string(value, buffer, buflen, next, false);
}

static CborError dup_string(const CborValue *value, uint8_t **buffer, size_t *buflen, CborValue *next, bool text) {
    size_t total;
    CborError err = cbor_value_calculate_string_length(value, &total);
    if (err) return err;
    *buffer = malloc(total + 1);
    if (!*buffer) return CborErrorOutOfMemory;
    size_t len = total + 1;
    err = copy_string(value, *buffer, &len, next, text);
    if (err) {
        free(*buffer);
        *buffer = NULL;
        return err;
    }
    *buflen = len;
    return CborNoError;
}

CborError cbor_value_dup_text_string(const CborValue *value, char **buffer, size_t *buflen, CborValue *next) {
    if (value->type != CborTextStringType) return CborErrorIllegalType;
    return dup_string(value, (uint8_t **)buffer, buflen, next, true);
}

CborError cbor_value_dup_byte_string(const CborValue *value, uint8_t **buffer, size_t *buflen, CborValue *next) {
    if (value->type != CborByteStringType) return CborErrorIllegalType;
    return dup_string(value, buffer, buflen, next, false);
}

CborError cbor_value_text_string_equals(const CborValue *value, const char *string, bool *result) {
    *result = false;
    if (value->type != CborTextStringType) return CborErrorIllegalType;
    size_t total;
    const uint8_t *after;
    CborError err = walk_string(value, NULL, &total, &after);
    if (err) return err;
    if (total != strlen(string)) return CborNoError;
    uint8_t *copy = malloc(total + 1);
    if (!copy) return CborErrorOutOfMemory;
    walk_string(value, copy, &total, &after);
    *result = memcmp(copy, string, total) == 0;
    free(copy);
    return CborNoError;
}

CborError cbor_value_map_find_value(const CborValue *map, const char *string, CborValue *element) {
    CborError err = cbor_value_enter_container(map, element);
    if (map->type != CborMapType) return CborErrorIllegalType;
    if (err) return err;
    while (!cbor_value_at_end(element)) {
        bool equal = false;
        if (element->type == CborTextStringType && (err = cbor_value_text_string_equals(element, string, &equal)))
            return err;
        if ((err = cbor_value_advance(element))) return err;
        if (equal) return CborNoError;
        if ((err = cbor_value_advance(element))) return err;
    }
    element->type = CborInvalidType;
    return CborNoError;
}

const char *cbor_error_string(CborError error) {
    switch (error) {
    case CborNoError: return "";
    case CborErrorUnknownLength: return "unknown length (attempted to get the length of a map/array/string of indeterminate length)";
    case CborErrorAdvancePastEOF: return "attempted to advance past EOF";
    case CborErrorIO: return "I/O error";
    case CborErrorGarbageAtEnd: return "garbage after the end of the content";
    case CborErrorUnexpectedEOF: return "unexpected end of data";
    case CborErrorUnexpectedBreak: return "unexpected 'break' byte";
    case CborErrorUnknownType: return "illegal byte (encodes future extension type)";
    case CborErrorIllegalType: return "mismatched string type in chunked string";
    case CborErrorIllegalNumber: return "illegal initial byte (encodes unspecified additional information)";
    case CborErrorIllegalSimpleType: return "illegal encoding of simple type smaller than 32";
    case CborErrorTooManyItems: return "too many items added to encoder";
    case CborErrorTooFewItems: return "too few items added to encoder";
    case CborErrorDataTooLarge: return "internal error: data too large";
    case CborErrorNestingTooDeep: return "internal error: too many nested containers found in recursive function";
    case CborErrorUnsupportedType: return "unsupported type";
    case CborErrorOutOfMemory: return "out of memory/need more memory";
    default: return "unknown error";
    }
}
