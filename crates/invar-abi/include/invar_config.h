/*
 * Reading an Invar plugin's config text in C or C++, without a TOML parser.
 *
 * The host passes `create` the scene's [plugins.config] table as flat TOML: one line per
 * value, `dotted.key = value`, the value inline TOML. For
 *
 *     [plugins.config]
 *     kp = 200.0
 *     mode = "fast"
 *     target = [0.3, 0.2, 0.4]
 *     [plugins.config.gains]
 *     kd = 28.0
 *
 * the text is "gains.kd = 28.0\nkp = 200.0\nmode = \"fast\"\ntarget = [0.3, 0.2, 0.4]\n".
 * The functions below find a key's line and read its value. Each returns INVAR_CONFIG_FOUND
 * (1), INVAR_CONFIG_ABSENT (0), or a negative INVAR_CONFIG_* code when the value is not what
 * was asked for; invar_config_error writes the message the host locates at the key:
 *
 *     double kp = 100.0;                                   // the default
 *     int r = invar_config_number(config, len, "kp", &kp);
 *     if (r < 0) return invar_config_error(out, "kp", r, "a number");
 *
 * and invar_config_unknown_key refuses keys the plugin does not know. Header-only: every
 * function is static inline. Numbers are read with strtod in the "C" locale's format.
 */

#ifndef INVAR_CONFIG_H
#define INVAR_CONFIG_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "invar_plugin.h"

#if defined(__cplusplus)
extern "C" {
#endif

/** The key is there and its value was read. */
#define INVAR_CONFIG_FOUND 1
/** The key is not there (the output is left unchanged: set the default first). */
#define INVAR_CONFIG_ABSENT 0
/** The value has another type than asked for. */
#define INVAR_CONFIG_WRONG_TYPE (-1)
/** An array has more elements than the output holds, or a string more bytes. */
#define INVAR_CONFIG_TOO_LONG (-2)

/**
 * The value text of `key` (a dotted key as the host writes it, e.g. "gains.kd") in `config`:
 * a pointer into `config` and its length in `*value_len`, or NULL when the key is absent.
 */
static inline const char *invar_config_find(const uint8_t *config, size_t len, const char *key,
                                            size_t *value_len) {
    const char *text = (const char *)config;
    size_t key_len = strlen(key);
    size_t line = 0;
    while (line < len) {
        size_t end = line;
        while (end < len && text[end] != '\n') end++;
        if (end - line > key_len + 3 && memcmp(text + line, key, key_len) == 0 &&
            memcmp(text + line + key_len, " = ", 3) == 0) {
            *value_len = end - line - key_len - 3;
            return text + line + key_len + 3;
        }
        line = end + 1;
    }
    return NULL;
}

/** Reads one number (an integer or a float, `inf` and `nan` included) at `s`; 0 if none. */
static inline int invar_config_parse_number(const char *s, size_t n, double *out, size_t *used) {
    char buf[64];
    size_t k = 0;
    while (k < n && k < sizeof buf - 1 && s[k] != 0 && strchr("+-0123456789.eEinfa", s[k]) != NULL) {
        buf[k] = s[k];
        k++;
    }
    buf[k] = 0;
    if (k == 0) return 0;
    char *end = NULL;
    double v = strtod(buf, &end);
    if (end != buf + k) return 0;
    *out = v;
    *used = k;
    return 1;
}

/** `key`'s value as a number into `*out`. */
static inline int invar_config_number(const uint8_t *config, size_t len, const char *key, double *out) {
    size_t n = 0, used = 0;
    const char *v = invar_config_find(config, len, key, &n);
    double x;
    if (v == NULL) return INVAR_CONFIG_ABSENT;
    if (!invar_config_parse_number(v, n, &x, &used) || used != n) return INVAR_CONFIG_WRONG_TYPE;
    *out = x;
    return INVAR_CONFIG_FOUND;
}

/** `key`'s value as a boolean (0 or 1) into `*out`. */
static inline int invar_config_bool(const uint8_t *config, size_t len, const char *key, int *out) {
    size_t n = 0;
    const char *v = invar_config_find(config, len, key, &n);
    if (v == NULL) return INVAR_CONFIG_ABSENT;
    if (n == 4 && memcmp(v, "true", 4) == 0) *out = 1;
    else if (n == 5 && memcmp(v, "false", 5) == 0) *out = 0;
    else return INVAR_CONFIG_WRONG_TYPE;
    return INVAR_CONFIG_FOUND;
}

/**
 * `key`'s value as a string into `out` (NUL-terminated, at most `capacity` bytes with the NUL);
 * the escapes \" \\ \n \t are decoded.
 */
static inline int invar_config_string(const uint8_t *config, size_t len, const char *key, char *out,
                                      size_t capacity) {
    size_t n = 0, i, k = 0;
    const char *v = invar_config_find(config, len, key, &n);
    if (v == NULL) return INVAR_CONFIG_ABSENT;
    if (n < 2 || v[0] != '"' || v[n - 1] != '"') return INVAR_CONFIG_WRONG_TYPE;
    for (i = 1; i + 1 < n; i++) {
        char c = v[i];
        if (c == '\\' && i + 2 < n) {
            c = v[++i];
            c = c == 'n' ? '\n' : c == 't' ? '\t' : c;
        }
        if (k + 1 >= capacity) return INVAR_CONFIG_TOO_LONG;
        out[k++] = c;
    }
    if (capacity == 0) return INVAR_CONFIG_TOO_LONG;
    out[k] = 0;
    return INVAR_CONFIG_FOUND;
}

/**
 * `key`'s value as an array of numbers into `out[0 .. *count)`, nested arrays read row after
 * row ([[0.0, 1.0], [2.0, 3.0]] gives 0, 1, 2, 3: the plugin knows its shape).
 */
static inline int invar_config_numbers(const uint8_t *config, size_t len, const char *key, double *out,
                                       size_t capacity, size_t *count) {
    size_t n = 0, i = 0, k = 0;
    const char *v = invar_config_find(config, len, key, &n);
    if (v == NULL) return INVAR_CONFIG_ABSENT;
    if (n < 2 || v[0] != '[') return INVAR_CONFIG_WRONG_TYPE;
    while (i < n) {
        char c = v[i];
        if (c == '[' || c == ']' || c == ',' || c == ' ') {
            i++;
            continue;
        }
        double x;
        size_t used = 0;
        if (!invar_config_parse_number(v + i, n - i, &x, &used)) return INVAR_CONFIG_WRONG_TYPE;
        if (k >= capacity) return INVAR_CONFIG_TOO_LONG;
        out[k++] = x;
        i += used;
    }
    *count = k;
    return INVAR_CONFIG_FOUND;
}

/**
 * Writes the message for a refused `key` into out->error, in the form the host locates at the
 * key in the scene, and returns INVAR_STATUS_BAD_CONFIG as a status for `create` to return.
 * `code` is what the reader returned; `expected` says what the key takes ("a number").
 */
static inline InvarStatus invar_config_error(InvarCreateResult *out, const char *key, int code,
                                             const char *expected) {
    const char *what = code == INVAR_CONFIG_TOO_LONG ? "too long" : code == INVAR_CONFIG_ABSENT ? "missing" : "wrong type";
    snprintf((char *)out->error, INVAR_ERROR_BYTES, "key `%s`: %s, expected %s", key, what, expected);
    InvarStatus status;
    status.code = INVAR_STATUS_BAD_CONFIG;
    return status;
}

/**
 * The first key in `config` that is not one of the `known_count` names in `known` (a key
 * "gains.kd" matches the name "gains"), as NUL-terminated text in `key` (`capacity` bytes);
 * 0 when every key is known. Refuse it with invar_config_unknown_key.
 */
static inline int invar_config_first_unknown(const uint8_t *config, size_t len, const char *const *known,
                                             size_t known_count, char *key, size_t capacity) {
    const char *text = (const char *)config;
    size_t line = 0, j;
    while (line < len) {
        size_t end = line, k = line;
        while (end < len && text[end] != '\n') end++;
        while (k < end && text[k] != ' ' && text[k] != '.') k++;
        int found = k == line;
        for (j = 0; j < known_count && !found; j++)
            found = strlen(known[j]) == k - line && memcmp(known[j], text + line, k - line) == 0;
        if (!found) {
            size_t m = k - line < capacity ? k - line : capacity - 1;
            memcpy(key, text + line, m);
            key[m] = 0;
            return 1;
        }
        line = end + 1;
    }
    return 0;
}

/** Writes "key `KEY`: unknown key" into out->error; returns INVAR_STATUS_BAD_CONFIG. */
static inline InvarStatus invar_config_unknown_key(InvarCreateResult *out, const char *key) {
    snprintf((char *)out->error, INVAR_ERROR_BYTES, "key `%s`: unknown key", key);
    InvarStatus status;
    status.code = INVAR_STATUS_BAD_CONFIG;
    return status;
}

#if defined(__cplusplus)
}  /* extern "C" */
#endif

#endif /* INVAR_CONFIG_H */
