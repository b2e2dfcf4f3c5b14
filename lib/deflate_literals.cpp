// Deflate by Huffman coding alone (deflate_literals.h).  Every section
// number is RFC 1951's ("DEFLATE Compressed Data Format Specification").
#include "deflate_literals.h"

#include <algorithm>
#include <cstdint>
#include <cstring>

namespace hdrfilm {

namespace {

// Bits packed starting at the least significant bit of each byte (3.1.1),
// into room made beforehand at the end of `out` (`room` bytes at most);
// done() gives back what was not used.
class BitWriter {
public:
    BitWriter(std::vector<unsigned char>& out, size_t room) : m_out(out), m_start(out.size())
    {
        out.resize(m_start + room);
        m_p = out.data() + m_start;
    }
    // `n` <= 32 bits of `bits` (no higher bits set), the first bit sent first.
    void put(uint32_t bits, int n)
    {
        m_acc |= uint64_t(bits) << m_n;
        m_n += n;
        if (m_n >= 32) {
            const uint32_t w = uint32_t(m_acc);
            m_p[0] = (unsigned char)w, m_p[1] = (unsigned char)(w >> 8);
            m_p[2] = (unsigned char)(w >> 16), m_p[3] = (unsigned char)(w >> 24);
            m_p += 4;
            m_acc >>= 32;
            m_n -= 32;
        }
    }
    // Zero bits up to the next byte boundary, and every bit held written.
    void align()
    {
        for (; m_n > 0; m_n -= 8, m_acc >>= 8)
            *m_p++ = (unsigned char)m_acc;
        m_acc = 0;
        m_n = 0;
    }
    void bytes(const unsigned char* b, size_t n)
    {
        std::memcpy(m_p, b, n);
        m_p += n;
    }
    void done() { m_out.resize(size_t(m_p - m_out.data())); }

private:
    std::vector<unsigned char>& m_out;
    size_t m_start;
    unsigned char* m_p;
    uint64_t m_acc = 0;
    int m_n = 0;
};

// Canonical codes from code lengths (3.2.2), bit-reversed, since a code is
// sent from its most significant bit (3.1.1) and BitWriter sends the least
// significant first.
void canonical_codes(const unsigned char* len, int n, uint16_t* code)
{
    unsigned count[16] = {0}, next[16] = {0};
    for (int i = 0; i < n; ++i)
        ++count[len[i]];
    count[0] = 0;
    unsigned c = 0;
    for (int bits = 1; bits < 16; ++bits) {
        c = (c + count[bits - 1]) << 1;
        next[bits] = c;
    }
    for (int i = 0; i < n; ++i) {
        code[i] = 0;
        if (len[i] == 0)
            continue;
        unsigned v = next[len[i]]++, r = 0;
        for (int b = 0; b < len[i]; ++b, v >>= 1)
            r = (r << 1) | (v & 1);
        code[i] = uint16_t(r);
    }
}

// The order in which the code length code's lengths are sent (3.2.7).
constexpr int kClOrder[19] = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15};

// One block of literals (3.2.7: BTYPE 10, dynamic Huffman codes).
void literal_block(const unsigned char* data, size_t n, bool final, BitWriter& bw)
{
    unsigned freq[257] = {0};
    for (size_t i = 0; i < n; ++i)
        ++freq[data[i]];
    freq[256] = 1;  // the end of the block
    unsigned char len[257 + 2];
    huffman_lengths(freq, 257, 15, len);
    // No lengths or distances are used; a complete distance code of two
    // 1-bit codes is what zlib sends then too (its trees.c forces two).
    len[257] = len[258] = 1;
    uint16_t code[257];
    canonical_codes(len, 257, code);
    uint32_t lit[257];  // a literal's code and, above it, its length
    for (int i = 0; i < 257; ++i)
        lit[i] = uint32_t(code[i]) | uint32_t(len[i]) << 16;

    // The 259 lengths, runs of zeros as symbols 17 (3-10) and 18 (11-138).
    struct Sym {
        unsigned char sym, extra_bits, extra;
    };
    Sym seq[259];
    int nseq = 0;
    unsigned clfreq[19] = {0};
    for (int i = 0; i < 259;) {
        int run = 1;
        if (len[i] == 0)
            while (i + run < 259 && len[i + run] == 0 && run < 138)
                ++run;
        if (run >= 11) {
            seq[nseq++] = {18, 7, (unsigned char)(run - 11)};
        } else if (run >= 3) {
            seq[nseq++] = {17, 3, (unsigned char)(run - 3)};
        } else {
            seq[nseq++] = {len[i], 0, 0};
            run = 1;
        }
        ++clfreq[seq[nseq - 1].sym];
        i += run;
    }
    unsigned char cllen[19];
    huffman_lengths(clfreq, 19, 7, cllen);
    uint16_t clcode[19];
    canonical_codes(cllen, 19, clcode);
    int hclen = 19;
    while (hclen > 4 && cllen[kClOrder[hclen - 1]] == 0)
        --hclen;

    bw.put(final ? 1 : 0, 1);
    bw.put(2, 2);                   // BTYPE 10: dynamic Huffman codes
    bw.put(257 - 257, 5);           // HLIT: literals 0-255 and the end of block
    bw.put(2 - 1, 5);               // HDIST: two distance codes
    bw.put(unsigned(hclen - 4), 4); // HCLEN
    for (int i = 0; i < hclen; ++i)
        bw.put(cllen[kClOrder[i]], 3);
    for (int i = 0; i < nseq; ++i) {
        bw.put(clcode[seq[i].sym], cllen[seq[i].sym]);
        if (seq[i].extra_bits)
            bw.put(seq[i].extra, seq[i].extra_bits);
    }
    for (size_t i = 0; i < n; ++i) {
        const uint32_t c = lit[data[i]];
        bw.put(c & 0xffff, int(c >> 16));
    }
    bw.put(code[256], len[256]);
}

// Huffman code lengths of the symbols with freq > 0 (at least two), by
// the two-queue construction over the frequencies sorted: `lens` of each,
// in the order of `syms`; the longest length.
int tree_lengths(const std::vector<int>& syms, const std::vector<uint64_t>& f, std::vector<int>& lens)
{
    const int m = int(syms.size());
    // Nodes 0..m-1 the leaves (sorted by weight), m.. the internal nodes,
    // made in increasing weight.
    std::vector<uint64_t> w(size_t(2 * m - 1));
    std::vector<int> parent(size_t(2 * m - 1), -1);
    for (int i = 0; i < m; ++i)
        w[size_t(i)] = f[size_t(syms[size_t(i)])];
    int leaf = 0, node = m, made = m;
    auto take = [&]() {
        if (leaf < m && (node >= made || w[size_t(leaf)] <= w[size_t(node)]))
            return leaf++;
        return node++;
    };
    for (; made < 2 * m - 1; ++made) {
        const int a = take(), b = take();
        w[size_t(made)] = w[size_t(a)] + w[size_t(b)];
        parent[size_t(a)] = parent[size_t(b)] = made;
    }
    // Depths from the root (the last node) down.
    std::vector<int> depth(size_t(2 * m - 1), 0);
    for (int i = 2 * m - 3; i >= 0; --i)
        depth[size_t(i)] = depth[size_t(parent[size_t(i)])] + 1;
    lens.assign(size_t(m), 0);
    int longest = 0;
    for (int i = 0; i < m; ++i) {
        lens[size_t(i)] = depth[size_t(i)];
        longest = std::max(longest, depth[size_t(i)]);
    }
    return longest;
}

}  // namespace

void huffman_lengths(const unsigned* freq, int n, int limit, unsigned char* len)
{
    std::memset(len, 0, size_t(n));
    std::vector<int> syms;
    for (int i = 0; i < n; ++i)
        if (freq[i])
            syms.push_back(i);
    if (syms.empty())
        return;
    if (syms.size() == 1) {  // a lone symbol and a partner: a complete 1-bit code
        len[syms[0]] = 1;
        len[syms[0] == 0 ? 1 : 0] = 1;
        return;
    }
    std::vector<uint64_t> f(freq, freq + n);
    std::vector<int> lens;
    for (;;) {
        std::stable_sort(syms.begin(), syms.end(), [&](int a, int b) { return f[size_t(a)] < f[size_t(b)]; });
        if (tree_lengths(syms, f, lens) <= limit)
            break;
        // Too deep: rare symbols against common ones deepen a tree, so the
        // frequencies are flattened (halved, none below 1) and the tree
        // built again.  The passes end: at worst every frequency is 1, a
        // depth of ceil(log2 n), within `limit` for the n coded here
        // (257 <= 2^15, 19 <= 2^7).
        for (int s : syms)
            f[size_t(s)] = std::max<uint64_t>(1, f[size_t(s)] >> 1);
    }
    for (size_t i = 0; i < syms.size(); ++i)
        len[syms[i]] = (unsigned char)lens[i];
}

void deflate_literals(const unsigned char* data, size_t n, bool last, std::vector<unsigned char>& out)
{
    // At most 15 bits a byte, and under 300 bytes of header a block.
    const size_t blocks = n / kLiteralBlock + 1;
    BitWriter bw(out, n * 2 + blocks * 300 + 16);
    size_t at = 0;
    do {
        const size_t m = std::min(kLiteralBlock, n - at);
        literal_block(data + at, m, last && at + m == n, bw);
        at += m;
    } while (at < n);
    if (!last) {
        // An empty stored block (3.2.4): BFINAL 0, BTYPE 00, to the byte
        // boundary, LEN 0 and NLEN 0xffff.
        bw.put(0, 3);
        bw.align();
        const unsigned char marker[4] = {0x00, 0x00, 0xff, 0xff};
        bw.bytes(marker, 4);
    } else {
        bw.align();
    }
    bw.done();
}

}  // namespace hdrfilm
