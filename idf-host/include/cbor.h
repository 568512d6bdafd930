/* cbor.h for the host build: a TinyCBOR-compatible subset written for the rig. The encoder writes
 * minimal-length heads, float32/float64 as given, definite or indefinite containers, and like
 * TinyCBOR keeps counting on a full buffer (CborErrorOutOfMemory, then
 * cbor_encoder_get_extra_bytes_needed). The parser walks values and containers and reads scalars. */
#pragma once
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum CborType {
    CborIntegerType = 0x00,
    CborByteStringType = 0x40,
    CborTextStringType = 0x60,
    CborArrayType = 0x80,
    CborMapType = 0xa0,
    CborTagType = 0xc0,
    CborSimpleType = 0xe0,
    CborBooleanType = 0xf5,
    CborNullType = 0xf6,
    CborUndefinedType = 0xf7,
    CborHalfFloatType = 0xf9,
    CborFloatType = 0xfa,
    CborDoubleType = 0xfb,
    CborInvalidType = 0xff
} CborType;

typedef uint64_t CborTag;

typedef enum CborError {
    CborNoError = 0,
    CborUnknownError,
    CborErrorUnknownLength,
    CborErrorAdvancePastEOF,
    CborErrorIO,
    CborErrorGarbageAtEnd = 256,
    CborErrorUnexpectedEOF,
    CborErrorUnexpectedBreak,
    CborErrorUnknownType,
    CborErrorIllegalType,
    CborErrorIllegalNumber,
    CborErrorIllegalSimpleType,
    CborErrorUnknownSimpleType = 512,
    CborErrorUnknownTag,
    CborErrorInappropriateTagForType,
    CborErrorDuplicateObjectKeys,
    CborErrorInvalidUtf8TextString,
    CborErrorExcludedType,
    CborErrorExcludedValue,
    CborErrorImproperValue,
    CborErrorOverlongEncoding,
    CborErrorMapKeyNotString,
    CborErrorMapNotSorted,
    CborErrorMapKeysNotUnique,
    CborErrorTooManyItems = 768,
    CborErrorTooFewItems,
    CborErrorDataTooLarge = 1024,
    CborErrorNestingTooDeep,
    CborErrorUnsupportedType,
    CborErrorOutOfMemory = (int)(~0U / 2 + 1),
    CborErrorInternalError = (int)(~0U / 2)
} CborError;

const char *cbor_error_string(CborError error);

#define CborIndefiniteLength SIZE_MAX

/* ---- encoder ---- */

typedef struct CborEncoder {
    union {
        uint8_t *ptr;
        ptrdiff_t bytes_needed;
    } data;
    uint8_t *end; /* NULL once the buffer ran out: data.bytes_needed counts what is missing */
    size_t remaining; /* items left + 1 in a definite container; 0 when indefinite */
    int flags;
} CborEncoder;

void cbor_encoder_init(CborEncoder *encoder, uint8_t *buffer, size_t size, int flags);
CborError cbor_encode_uint(CborEncoder *encoder, uint64_t value);
CborError cbor_encode_int(CborEncoder *encoder, int64_t value);
CborError cbor_encode_negative_int(CborEncoder *encoder, uint64_t absolute_value);
CborError cbor_encode_simple_value(CborEncoder *encoder, uint8_t value);
CborError cbor_encode_tag(CborEncoder *encoder, CborTag tag);
CborError cbor_encode_text_string(CborEncoder *encoder, const char *string, size_t length);
CborError cbor_encode_byte_string(CborEncoder *encoder, const uint8_t *string, size_t length);
CborError cbor_encode_floating_point(CborEncoder *encoder, CborType fpType, const void *value);
CborError cbor_encoder_create_array(CborEncoder *parent, CborEncoder *arrayEncoder, size_t length);
CborError cbor_encoder_create_map(CborEncoder *parent, CborEncoder *mapEncoder, size_t length);
CborError cbor_encoder_close_container(CborEncoder *parent, const CborEncoder *containerEncoder);
CborError cbor_encoder_close_container_checked(CborEncoder *parent, const CborEncoder *containerEncoder);

static inline CborError cbor_encode_text_stringz(CborEncoder *encoder, const char *string) {
    size_t n = 0;
    while (string[n]) n++;
    return cbor_encode_text_string(encoder, string, n);
}
static inline CborError cbor_encode_boolean(CborEncoder *encoder, bool value) {
    return cbor_encode_simple_value(encoder, (uint8_t)((int)value + 20));
}
static inline CborError cbor_encode_null(CborEncoder *encoder) { return cbor_encode_simple_value(encoder, 22); }
static inline CborError cbor_encode_undefined(CborEncoder *encoder) { return cbor_encode_simple_value(encoder, 23); }
static inline CborError cbor_encode_half_float(CborEncoder *encoder, const void *value) {
    return cbor_encode_floating_point(encoder, CborHalfFloatType, value);
}
static inline CborError cbor_encode_float(CborEncoder *encoder, float value) {
    return cbor_encode_floating_point(encoder, CborFloatType, &value);
}
static inline CborError cbor_encode_double(CborEncoder *encoder, double value) {
    return cbor_encode_floating_point(encoder, CborDoubleType, &value);
}
static inline size_t cbor_encoder_get_buffer_size(const CborEncoder *encoder, const uint8_t *buffer) {
    return (size_t)(encoder->data.ptr - buffer);
}
static inline size_t cbor_encoder_get_extra_bytes_needed(const CborEncoder *encoder) {
    return encoder->end ? 0 : (size_t)encoder->data.bytes_needed;
}

/* ---- parser ---- */

enum CborParserGlobalFlags { CborValidateCanonicalFormat = 0 };

typedef struct CborParser {
    const uint8_t *end;
    uint32_t flags;
} CborParser;

typedef struct CborValue {
    const CborParser *parser;
    const uint8_t *ptr;  /* head of the current item */
    uint32_t remaining;  /* items left in the container, UINT32_MAX when indefinite */
    uint16_t extra;
    uint8_t type;        /* CborType of the current item */
    uint8_t flags;
} CborValue;

CborError cbor_parser_init(const uint8_t *buffer, size_t size, uint32_t flags, CborParser *parser, CborValue *it);
CborError cbor_value_validate_basic(const CborValue *it);
bool cbor_value_at_end(const CborValue *it);
const uint8_t *cbor_value_get_next_byte(const CborValue *it);
CborError cbor_value_advance_fixed(CborValue *it);
CborError cbor_value_advance(CborValue *it);
bool cbor_value_is_container(const CborValue *it);
CborError cbor_value_enter_container(const CborValue *it, CborValue *recursed);
CborError cbor_value_leave_container(CborValue *it, const CborValue *recursed);
CborType cbor_value_get_type(const CborValue *value);
bool cbor_value_is_length_known(const CborValue *value);
CborError cbor_value_get_array_length(const CborValue *value, size_t *length);
CborError cbor_value_get_map_length(const CborValue *value, size_t *length);
CborError cbor_value_get_raw_integer(const CborValue *value, uint64_t *result);
CborError cbor_value_get_uint64(const CborValue *value, uint64_t *result);
CborError cbor_value_get_int64(const CborValue *value, int64_t *result);
CborError cbor_value_get_int(const CborValue *value, int *result);
CborError cbor_value_get_int64_checked(const CborValue *value, int64_t *result);
CborError cbor_value_get_int_checked(const CborValue *value, int *result);
CborError cbor_value_get_boolean(const CborValue *value, bool *result);
CborError cbor_value_get_simple_type(const CborValue *value, uint8_t *result);
CborError cbor_value_get_tag(const CborValue *value, CborTag *result);
CborError cbor_value_get_half_float(const CborValue *value, void *result);
CborError cbor_value_get_half_float_as_float(const CborValue *value, float *result);
CborError cbor_value_get_float(const CborValue *value, float *result);
CborError cbor_value_get_double(const CborValue *value, double *result);
CborError cbor_value_get_string_length(const CborValue *value, size_t *length);
CborError cbor_value_calculate_string_length(const CborValue *value, size_t *length);
CborError cbor_value_copy_text_string(const CborValue *value, char *buffer, size_t *buflen, CborValue *next);
CborError cbor_value_copy_byte_string(const CborValue *value, uint8_t *buffer, size_t *buflen, CborValue *next);
CborError cbor_value_dup_text_string(const CborValue *value, char **buffer, size_t *buflen, CborValue *next);
CborError cbor_value_dup_byte_string(const CborValue *value, uint8_t **buffer, size_t *buflen, CborValue *next);
CborError cbor_value_text_string_equals(const CborValue *value, const char *string, bool *result);
CborError cbor_value_map_find_value(const CborValue *map, const char *string, CborValue *element);

static inline bool cbor_value_is_valid(const CborValue *value) { return value->type != CborInvalidType; }
static inline bool cbor_value_is_null(const CborValue *value) { return value->type == CborNullType; }
static inline bool cbor_value_is_undefined(const CborValue *value) { return value->type == CborUndefinedType; }
static inline bool cbor_value_is_boolean(const CborValue *value) { return value->type == CborBooleanType; }
static inline bool cbor_value_is_simple_type(const CborValue *value) { return value->type == CborSimpleType; }
static inline bool cbor_value_is_integer(const CborValue *value) { return value->type == CborIntegerType; }
static inline bool cbor_value_is_unsigned_integer(const CborValue *value) {
    return value->type == CborIntegerType && (value->ptr[0] & 0xe0) == 0x00;
}
static inline bool cbor_value_is_negative_integer(const CborValue *value) {
    return value->type == CborIntegerType && (value->ptr[0] & 0xe0) == 0x20;
}
static inline bool cbor_value_is_tag(const CborValue *value) { return value->type == CborTagType; }
static inline bool cbor_value_is_byte_string(const CborValue *value) { return value->type == CborByteStringType; }
static inline bool cbor_value_is_text_string(const CborValue *value) { return value->type == CborTextStringType; }
static inline bool cbor_value_is_array(const CborValue *value) { return value->type == CborArrayType; }
static inline bool cbor_value_is_map(const CborValue *value) { return value->type == CborMapType; }
static inline bool cbor_value_is_half_float(const CborValue *value) { return value->type == CborHalfFloatType; }
static inline bool cbor_value_is_float(const CborValue *value) { return value->type == CborFloatType; }
static inline bool cbor_value_is_double(const CborValue *value) { return value->type == CborDoubleType; }

#ifdef __cplusplus
}
#endif
