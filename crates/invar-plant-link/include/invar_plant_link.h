/*
 * The Invar external-plant protocol, version 1, for a plant written in C or C++ (a hardware
 * driver, another simulator): the message layout of docs/external-plant.md as constants, the
 * 32-byte header as a struct, and inline helpers that write and read messages in a byte
 * buffer. One message is one datagram (a Unix datagram socket or UDP); sending and receiving
 * are the caller's.
 *
 * Every number is little-endian and f64 is IEEE 754 binary64: these helpers copy bytes as they
 * are, so they are for little-endian machines (x86-64, AArch64 as usually run); the header
 * refuses to compile elsewhere.
 *
 * crates/invar-plant-link/tests/c_header.rs compiles a plant's side with this header and checks
 * it against the Rust library, both ways.
 */

#ifndef INVAR_PLANT_LINK_H
#define INVAR_PLANT_LINK_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#if defined(__BYTE_ORDER__) && (__BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__)
#error "invar_plant_link.h copies numbers as they are in memory: it needs a little-endian machine"
#endif

#if defined(__cplusplus)
extern "C" {
#endif

/* The first four bytes of every message. */
#define INVAR_LINK_MAGIC "INVL"
/* The protocol version. */
#define INVAR_LINK_VERSION 1
/* Most joints a message carries. */
#define INVAR_LINK_MAX_JOINTS 16
/* Bytes of the header. */
#define INVAR_LINK_HEADER_BYTES 32
/* Bytes of the largest message (a state with everything at 16 joints). */
#define INVAR_LINK_MAX_MESSAGE (32 + 8 * (3 * 16 + 3 + 7 * 17))

/* Kinds (header bytes 6-7). */
#define INVAR_LINK_HELLO 1
#define INVAR_LINK_WELCOME 2
#define INVAR_LINK_STATE 3
#define INVAR_LINK_COMMAND 4
#define INVAR_LINK_BYE 5

/* What a state carries after the joint positions, in this order (flags of State, Welcome). */
#define INVAR_LINK_CARRIES_VELOCITY 0x1
#define INVAR_LINK_CARRIES_EFFORT 0x2
#define INVAR_LINK_CARRIES_FORCE 0x4
#define INVAR_LINK_CARRIES_POSES 0x8
#define INVAR_LINK_CARRIES_ALL 0xf

/* Command modes (the low byte of the flags of Hello, Command). */
#define INVAR_LINK_TORQUE 0
#define INVAR_LINK_POSITION 1
#define INVAR_LINK_VELOCITY 2
#define INVAR_LINK_MODE_BITS 0xff
/* Above the mode: the host's commands carry a force on the tool (3 values after the n). */
#define INVAR_LINK_TOOL_FORCE 0x100

/* The header, as it lies in a message (no padding: every field on its natural alignment). */
typedef struct InvarLinkHeader {
  char magic[4];     /* "INVL" */
  uint16_t version;  /* INVAR_LINK_VERSION */
  uint16_t kind;     /* INVAR_LINK_HELLO … INVAR_LINK_BYE */
  uint32_t length;   /* the whole message, header included, in bytes */
  uint16_t joints;   /* n, at most INVAR_LINK_MAX_JOINTS */
  uint16_t flags;    /* State, Welcome: INVAR_LINK_CARRIES_*; Hello, Command: the mode | INVAR_LINK_TOOL_FORCE */
  uint64_t seq;      /* a state's number; a command repeats its state's */
  double time;       /* s: a state's time; a command repeats its state's */
} InvarLinkHeader;

#if defined(__cplusplus)
static_assert(sizeof(InvarLinkHeader) == INVAR_LINK_HEADER_BYTES, "the header is 32 bytes");
#else
_Static_assert(sizeof(InvarLinkHeader) == INVAR_LINK_HEADER_BYTES, "the header is 32 bytes");
#endif

/* Values of a state's payload at n joints with these flags. */
static inline size_t invar_link_state_values(size_t n, uint16_t flags) {
  size_t v = n;
  if (flags & INVAR_LINK_CARRIES_VELOCITY) v += n;
  if (flags & INVAR_LINK_CARRIES_EFFORT) v += n;
  if (flags & INVAR_LINK_CARRIES_FORCE) v += 3;
  if (flags & INVAR_LINK_CARRIES_POSES) v += 7 * (n + 1);
  return v;
}

/* Writes a header for a message of `values` payload values into buf; returns the message's
 * length in bytes (the caller then writes the values with invar_link_put). */
static inline size_t invar_link_put_header(uint8_t *buf, uint16_t kind, uint16_t joints, uint16_t flags,
                                           uint64_t seq, double time, size_t values) {
  InvarLinkHeader h;
  memcpy(h.magic, INVAR_LINK_MAGIC, 4);
  h.version = INVAR_LINK_VERSION;
  h.kind = kind;
  h.length = (uint32_t)(INVAR_LINK_HEADER_BYTES + 8 * values);
  h.joints = joints;
  h.flags = flags;
  h.seq = seq;
  h.time = time;
  memcpy(buf, &h, sizeof h);
  return h.length;
}

/* Writes payload value i (from 0) of the message in buf. */
static inline void invar_link_put(uint8_t *buf, size_t i, double v) {
  memcpy(buf + INVAR_LINK_HEADER_BYTES + 8 * i, &v, 8);
}

/* Reads payload value i (from 0) of the message in buf. */
static inline double invar_link_get(const uint8_t *buf, size_t i) {
  double v;
  memcpy(&v, buf + INVAR_LINK_HEADER_BYTES + 8 * i, 8);
  return v;
}

/* Checks the `len` bytes of one datagram in buf and copies its header into *h: 0 if it is a
 * message of this version whose length matches its kind, joints and flags; otherwise a
 * negative code: -1 short, -2 magic, -3 version, -4 kind, -5 joints, -6 flags, -7 length.
 * (Whether every value is finite is the caller's to check, as the Rust side does.) */
static inline int invar_link_read_header(const uint8_t *buf, size_t len, InvarLinkHeader *h) {
  size_t values;
  if (len < INVAR_LINK_HEADER_BYTES) return -1;
  memcpy(h, buf, sizeof *h);
  if (memcmp(h->magic, INVAR_LINK_MAGIC, 4) != 0) return -2;
  if (h->version != INVAR_LINK_VERSION) return -3;
  if (h->kind < INVAR_LINK_HELLO || h->kind > INVAR_LINK_BYE) return -4;
  if (h->joints > INVAR_LINK_MAX_JOINTS) return -5;
  switch (h->kind) {
    case INVAR_LINK_HELLO:
    case INVAR_LINK_WELCOME:
      values = 1;
      break;
    case INVAR_LINK_STATE:
      if (h->flags & ~INVAR_LINK_CARRIES_ALL) return -6;
      values = invar_link_state_values(h->joints, h->flags);
      break;
    case INVAR_LINK_COMMAND:
      if (h->flags & ~(INVAR_LINK_MODE_BITS | INVAR_LINK_TOOL_FORCE)) return -6;
      values = h->joints + ((h->flags & INVAR_LINK_TOOL_FORCE) ? 3 : 0);
      break;
    default:
      values = 0;
      break;
  }
  if (h->length != INVAR_LINK_HEADER_BYTES + 8 * values || len != h->length) return -7;
  return 0;
}

#if defined(__cplusplus)
}
#endif

#endif /* INVAR_PLANT_LINK_H */
