/* A TinyCBOR-compatible CBOR encoder (cborencoder.c's API: RFC 8949 heads, strings, containers,
 * tags, simple values and floats), written for the host build; the parser is cbor_parser.c. */
#include <stdlib.h>
#include <string.h>
#include "cbor.h"

#define ENCODER_UNKNOWN_LENGTH 0x100 /* flag: an indefinite-length container */

void cbor_encoder_init(CborEncoder *e, uint8_t *buffer, size_t size, int flags) {
    e->data.ptr = buffer;
    e->end = buffer + size;
    e->remaining = 2;
    e->flags = flags;
}

static CborError append(CborEncoder *e, const uint8_t *bytes, size_t n) {
    if (e->end && (size_t)(e->end - e->data.ptr) >= n) {
        memcpy(e->data.ptr, bytes, n);
        e->data.ptr += n;
        return CborNoError;
    }
    if (e->end) { /* first overflow: switch to counting the bytes that did not fit */
        ptrdiff_t missing = (ptrdiff_t)n - (e->end - e->data.ptr);
        e->end = NULL;
        e->data.bytes_needed = missing;
    } else {
        e->data.bytes_needed += (ptrdiff_t)n;
    }
    return CborErrorOutOfMemory;
}

static CborError append_head(CborEncoder *e, uint8_t major, uint64_t value) {
    uint8_t buf[9];
    size_t n;
    if (value < 24) {
        buf[0] = (uint8_t)(major | value);
        n = 1;
    } else {
        int bytes = value <= 0xff ? 1 : value <= 0xffff ? 2 : value <= 0xffffffffull ? 4 : 8;
        buf[0] = (uint8_t)(major | (bytes == 1 ? 24 : bytes == 2 ? 25 : bytes == 4 ? 26 : 27));
        for (int i = 0; i < bytes; i++) buf[1 + i] = (uint8_t)(value >> (8 * (bytes - 1 - i)));
        n = 1 + (size_t)bytes;
    }
    return append(e, buf, n);
}

static void count_item(CborEncoder *e) {
    if (e->remaining) e->remaining--;
}

CborError cbor_encode_uint(CborEncoder *e, uint64_t value) {
    count_item(e);
    return append_head(e, 0x00, value);
}

CborError cbor_encode_negative_int(CborEncoder *e, uint64_t absolute_value) {
    count_item(e);
    return append_head(e, 0x20, absolute_value - 1);
}

CborError cbor_encode_int(CborEncoder *e, int64_t value) {
    count_item(e);
    /* -1 - value without overflow: ~value */
    return value >= 0 ? append_head(e, 0x00, (uint64_t)value) : append_head(e, 0x20, ~(uint64_t)value);
}

CborError cbor_encode_simple_value(CborEncoder *e, uint8_t value) {
    if (value >= 24 && value < 32) return CborErrorIllegalSimpleType;
    count_item(e);
    return append_head(e, 0xe0, value);
}

CborError cbor_encode_tag(CborEncoder *e, CborTag tag) { return append_head(e, 0xc0, tag); }

static CborError encode_string(CborEncoder *e, uint8_t major, const void *s, size_t n) {
    count_item(e);
    CborError err = append_head(e, major, n);
    CborError err2 = append(e, s, n);
    return err ? err : err2;
}

CborError cbor_encode_text_string(CborEncoder *e, const char *s, size_t n) { return encode_string(e, 0x60, s, n); }
CborError cbor_encode_byte_string(CborEncoder *e, const uint8_t *s, size_t n) { return encode_string(e, 0x40, s, n); }

CborError cbor_encode_floating_point(CborEncoder *e, CborType type, const void *value) {
    uint8_t buf[9];
    size_t size = type == CborHalfFloatType ? 2 : type == CborFloatType ? 4 : type == CborDoubleType ? 8 : 0;
    if (size == 0) return CborErrorIllegalType;
    uint64_t bits = 0;
    if (size == 2) {
        uint16_t v;
        memcpy(&v, value, 2);
        bits = v;
    } else if (size == 4) {
        uint32_t v;
        memcpy(&v, value, 4);
        bits = v;
    } else {
        memcpy(&bits, value, 8);
    }
    buf[0] = (uint8_t)type;
    for (size_t i = 0; i < size; i++) buf[1 + i] = (uint8_t)(bits >> (8 * (size - 1 - i)));
    count_item(e);
    return append(e, buf, 1 + size);
}

static CborError create_container(CborEncoder *parent, CborEncoder *child, size_t length, uint8_t major) {
    count_item(parent);
    child->data = parent->data;
    child->end = parent->end;
    child->flags = parent->flags & ~ENCODER_UNKNOWN_LENGTH;
    CborError err;
    if (length == CborIndefiniteLength) {
        child->flags |= ENCODER_UNKNOWN_LENGTH;
        child->remaining = 0;
        uint8_t b = (uint8_t)(major | 31);
        err = append(child, &b, 1);
    } else {
        child->remaining = (major == 0xa0 ? 2 * length : length) + 1;
        err = append_head(child, major, length);
    }
    return err;
}

CborError cbor_encoder_create_array(CborEncoder *parent, CborEncoder *child, size_t length) {
    return create_container(parent, child, length, 0x80);
}

CborError cbor_encoder_create_map(CborEncoder *parent, CborEncoder *child, size_t length) {
    if (length != CborIndefiniteLength && length > SIZE_MAX / 2) return CborErrorDataTooLarge;
    return create_container(parent, child, length, 0xa0);
}

CborError cbor_encoder_close_container(CborEncoder *parent, const CborEncoder *child) {
    parent->data = child->data;
    parent->end = child->end;
    if (child->flags & ENCODER_UNKNOWN_LENGTH) {
        uint8_t brk = 0xff;
        return append(parent, &brk, 1);
    }
    if (child->remaining != 1) return child->remaining == 0 ? CborErrorTooManyItems : CborErrorTooFewItems;
    return parent->end ? CborNoError : CborErrorOutOfMemory;
}

CborError cbor_encoder_close_container_checked(CborEncoder *parent, const CborEncoder *child) {
    return cbor_encoder_close_container(parent, child);
}
