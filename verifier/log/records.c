/* The variable bytes of a chunk's MCAP Message records, written point by point.
 *
 * Python (verifier/log/records_c.py) lays out the records of one communication point - one
 * Message record per channel, constant bytes (opcode, length, channel id, protobuf tags)
 * already in place - and describes every variable part as an Op: where it goes in the
 * point's records, what it is, and for a value which source (a channel's Reals, Integers
 * or Booleans in the master's chunk storage) and which column of it. vr_fill() then writes rows k0 .. k0+rows-1:
 *   sequence = k (uint32), log_time = publish_time = time zero + round(t * 1e9) (uint64,
 *   ties to even, as NumPy's rint), t = t0 + k h (double), and each value: a double as its
 *   8 bytes, an Integer as its 4, a Boolean as one byte 0 or 1 (nonzero = true).
 * It also returns each point's log time in ns[], for the chunk's message index.
 *
 * Every field is little-endian (MCAP and protobuf fixed-width types); the host must be too.
 * Built with -ffp-contract=off: t0 + k h rounds twice, as Python's and NumPy's do.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the log's records are little-endian; this host is not"
#endif

#if defined(_WIN32)
#define VR_EXPORT __declspec(dllexport)
#else
#define VR_EXPORT __attribute__((visibility("default")))
#endif

/* kinds, shared with records_c.py */
enum { VR_F64, VR_I32, VR_BOOL, VR_SEQ, VR_STAMP, VR_T };

typedef struct {
    long long dst;       /* byte offset inside the point's records */
    int kind;
    int slot;            /* values: the source, base[slot] and stride[slot] */
    long long col;       /* values: byte offset of the column inside a source row */
} Op;

/* base[slot]: a source's row 0 (channel c's Reals, Integers, Booleans are slots 3c .. 3c+2),
 * stride[slot]: bytes from one of its rows to the next */
VR_EXPORT void vr_fill(unsigned char *buf, long long step, const Op *ops, long long n_ops,
                       const char *const *base, const long long *stride,
                       long long k0, long long rows, double t0, double h,
                       unsigned long long zero_ns, unsigned long long *ns)
{
    for (long long r = 0; r < rows; r++) {
        long long k = k0 + r;
        double t = t0 + (double)k * h;
        uint64_t stamp = (uint64_t)rint(t * 1e9) + (uint64_t)zero_ns;
        uint32_t seq = (uint32_t)k;
        unsigned char *rec = buf + r * step;
        ns[r] = stamp;
        for (long long i = 0; i < n_ops; i++) {
            const Op *op = &ops[i];
            unsigned char *d = rec + op->dst;
            switch (op->kind) {
            case VR_F64:
                memcpy(d, base[op->slot] + r * stride[op->slot] + op->col, 8);
                break;
            case VR_I32:
                memcpy(d, base[op->slot] + r * stride[op->slot] + op->col, 4);
                break;
            case VR_BOOL: {
                int32_t v;
                memcpy(&v, base[op->slot] + r * stride[op->slot] + op->col, 4);
                *d = v != 0;
                break;
            }
            case VR_SEQ: memcpy(d, &seq, 4); break;
            case VR_STAMP: memcpy(d, &stamp, 8); memcpy(d + 8, &stamp, 8); break;
            case VR_T: memcpy(d, &t, 8); break;
            }
        }
    }
}
