/* A small strict JSON reader (RFC 8259) for the calibration file: parses a
 * buffer into a fixed pool of nodes, no allocation. Grammar errors, a byte-order
 * mark, NUL, invalid UTF-8, a \u escape of a lone surrogate, duplicate or escaped
 * keys, numbers longer than the grammar's or beyond a double, nesting deeper than
 * ADISD_JSON_MAX_DEPTH and pools that run out are reported with line and column
 * (the grammar: mpcal/calib_grammar.h, common/formats/README.md). */
#ifndef ADISD_JSON_H
#define ADISD_JSON_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#include "mpcal/calib_grammar.h"

/* the calibration grammar's limits: every value and every key takes one node */
#define ADISD_JSON_MAX_NODES MPCAL_CALIB_MAX_NODES
#define ADISD_JSON_MAX_DEPTH MPCAL_CALIB_MAX_DEPTH

enum adisd_json_type {
	ADISD_JSON_NULL,
	ADISD_JSON_FALSE,
	ADISD_JSON_TRUE,
	ADISD_JSON_NUMBER,
	ADISD_JSON_STRING,
	ADISD_JSON_ARRAY,
	ADISD_JSON_OBJECT
};

struct adisd_json_node {
	enum adisd_json_type type;
	uint32_t start, len; /* source text (strings: without the quotes) */
	int32_t key;         /* object members: node index of the key string, else -1 */
	int32_t first_child; /* arrays and objects */
	int32_t next;        /* next sibling */
	uint32_t n_children;
	double number;
};

struct adisd_json {
	const char *text;
	size_t text_len;
	uint32_t n_nodes;
	struct adisd_json_node nodes[ADISD_JSON_MAX_NODES];
};

/* 0, or -1 with "line L, column C: reason" in err. Root is node 0. */
int adisd_json_parse(struct adisd_json *j, const char *text, size_t len, char *err, size_t errlen);
/* Member of an object by key (keys without escapes), or -1. */
int32_t adisd_json_get(const struct adisd_json *j, int32_t obj, const char *key);
/* i-th element of an array, or -1. */
int32_t adisd_json_at(const struct adisd_json *j, int32_t arr, uint32_t i);
/* String node, its escapes decoded, equals s. */
bool adisd_json_str_eq(const struct adisd_json *j, int32_t node, const char *s);
/* Copies a string node, escapes decoded (UTF-8), into out; cut at a character. */
void adisd_json_str_copy(const struct adisd_json *j, int32_t node, char *out, size_t outlen);

#ifdef __cplusplus
}
#endif
#endif
