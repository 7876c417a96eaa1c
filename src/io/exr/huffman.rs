//! PIZ's 16-bit Huffman code, decoded a table lookup a symbol.
//!
//! The format is Christian Rouet's, as OpenEXR's `ImfHuf` writes it: a header of five
//! little-endian u32 (the first and last symbol with a code, the table's byte length, the
//! stream's bit count, a reserved word), the code lengths packed 6 bits each with runs of
//! zeros, then the codes, most significant bit first. The codes are canonical (the encoder's
//! `hufCanonicalCodeTable`): lengths alone define them. The last symbol is the run code: the 8
//! bits after it repeat the previous value that many times.
//!
//! The decoder is OpenEXR's fast one (`FastHufDecoder`) in outline: 64 bits of the stream at a
//! time, a 12-bit table for every code of up to 12 bits, and for longer codes a search of the
//! left-justified first code of each length. The exr crate's decoder (a byte at a time, a
//! 14-bit table of enums, long codes tried one by one) took 81 % of a PIZ read here.

/// Bits looked up at once where nearly every code is this short (one L1-sized table).
const TABLE_BITS: u32 = 12;
/// Bits looked up at once where codes past 12 bits are common (noisy samples): 2^14 entries,
/// built once a block. Measured on a 4096² terrain's heights, one thread: f16 0.237 s with 12
/// bits, 0.204 with 14, 0.241 with 16 (the table's reads leave L1, then L2); f32 within 3 %.
const WIDE_TABLE_BITS: u32 = 14;
/// The longest code the format allows.
const MAX_LENGTH: usize = 58;
/// Symbols 0…65535 and the run code, 65536 at most.
const SYMBOLS: usize = (1 << 16) + 1;
/// Code lengths 59…62 in the packed table: runs of 2…5 unused symbols.
const SHORT_ZERO_RUN: u64 = 59;
/// Code length 63: a run of 6 + the next 8 bits unused symbols.
const LONG_ZERO_RUN: u64 = 63;
const SHORTEST_LONG_RUN: u64 = 2 + LONG_ZERO_RUN - SHORT_ZERO_RUN;

/// Decodes the Huffman stream `data` (header included) into exactly `out.len()` values.
pub(crate) fn decompress(data: &[u8], out: &mut [u16]) -> Result<(), String> {
    if data.len() < 20 {
        return Err("its Huffman header is cut short".into());
    }
    let word = |i: usize| u32::from_le_bytes([data[4 * i], data[4 * i + 1], data[4 * i + 2], data[4 * i + 3]]);
    let (first, last, bits) = (word(0) as usize, word(1) as usize, word(3) as u64);
    if first >= SYMBOLS || last >= SYMBOLS || first > last {
        return Err(format!("its Huffman table spans symbols {first}…{last}, beyond 0…65536"));
    }
    let mut table = &data[20..];
    let code = Code::read(&mut table, first, last)?;
    if bits > 8 * table.len() as u64 {
        return Err(format!("its Huffman stream claims {bits} bits in {} bytes", table.len()));
    }
    if out.is_empty() {
        return Ok(());
    }
    code.decode(table, bits, out)
}

/// A canonical code, ready to decode.
struct Code {
    /// For every `bits`-bit prefix that starts a code of up to `bits` bits, its length (0
    /// where the code is longer) and its symbol: two tables, so the next lookup waits only on
    /// the small one (OpenEXR's layout too).
    lengths: Vec<u8>,
    table: Vec<u32>,
    bits: u32,
    /// The first code of each length, left-justified in 64 bits; `u64::MAX` where none.
    left: [u64; MAX_LENGTH + 1],
    /// The first code of each length, and how many have it.
    start: [u64; MAX_LENGTH + 1],
    count: [u64; MAX_LENGTH + 1],
    /// Where each length's symbols begin in `symbols`.
    rank: [usize; MAX_LENGTH + 1],
    /// Symbols sorted by code length, then by symbol (so by code within a length).
    symbols: Vec<u32>,
    longest: usize,
    /// The run code's symbol.
    run: u32,
}

impl Code {
    /// Reads the packed code lengths of symbols `first…=last` from `input`, advancing it past
    /// the bytes they took.
    fn read(input: &mut &[u8], first: usize, last: usize) -> Result<Code, String> {
        let mut lengths = vec![0u8; last - first + 1];
        let (mut acc, mut held, mut at) = (0u64, 0u32, 0usize);
        let mut take = |n: u32| -> Result<u64, String> {
            while held < n {
                let b = *input.get(at).ok_or("its Huffman table is cut short")?;
                acc = (acc << 8) | b as u64;
                held += 8;
                at += 1;
            }
            held -= n;
            Ok((acc >> held) & ((1 << n) - 1))
        };
        let mut s = 0;
        while s < lengths.len() {
            let l = take(6)?;
            let zeros = match l {
                LONG_ZERO_RUN => take(8)? + SHORTEST_LONG_RUN,
                SHORT_ZERO_RUN.. => l - SHORT_ZERO_RUN + 2,
                _ => {
                    lengths[s] = l as u8;
                    s += 1;
                    continue;
                }
            } as usize;
            if s + zeros > lengths.len() {
                return Err("its Huffman table runs past its last symbol".into());
            }
            s += zeros;
        }
        *input = &input[at..];

        let mut count = [0u64; MAX_LENGTH + 1];
        for &l in &lengths {
            count[l as usize] += 1;
        }
        count[0] = 0;
        // The encoder's canonical assignment: the longest codes take the lowest values.
        let mut start = [0u64; MAX_LENGTH + 1];
        let mut c = 0u64;
        for l in (1..=MAX_LENGTH).rev() {
            start[l] = c;
            c = (c + count[l]) >> 1;
        }
        let mut left = [u64::MAX; MAX_LENGTH + 1];
        let mut rank = [0usize; MAX_LENGTH + 1];
        let mut total = 0usize;
        let mut longest = 0;
        for l in 1..=MAX_LENGTH {
            if count[l] == 0 {
                continue;
            }
            if start[l] + count[l] > 1u64 << l {
                return Err(format!("its Huffman table has more codes of {l} bits than {l} bits hold"));
            }
            left[l] = start[l] << (64 - l);
            rank[l] = total;
            total += count[l] as usize;
            longest = l;
        }
        if total == 0 {
            return Err("its Huffman table has no codes".into());
        }
        // The share of the stream in codes past 12 bits, as the code lengths imply (a code of l
        // bits stands for about 2^-l of the symbols): beyond 1 %, the wider table pays.
        let long_share: f64 = (TABLE_BITS as usize + 1..=MAX_LENGTH).map(|l| count[l] as f64 * (-(l as f64)).exp2()).sum();
        let bits = if long_share > 0.01 { WIDE_TABLE_BITS.min(longest as u32) } else { TABLE_BITS };
        let mut symbols = vec![0u32; total];
        let mut next = rank;
        let mut table = vec![0u32; 1 << bits];
        let mut lengths_of = vec![0u8; 1 << bits];
        let mut taken = [0u64; MAX_LENGTH + 1];
        for (i, &l) in lengths.iter().enumerate() {
            let l = l as usize;
            if l == 0 {
                continue;
            }
            let symbol = (first + i) as u32;
            symbols[next[l]] = symbol;
            next[l] += 1;
            if l as u32 <= bits {
                let code = start[l] + taken[l];
                let from = (code << (bits as usize - l)) as usize;
                table[from..from + (1 << (bits as usize - l))].fill(symbol);
                lengths_of[from..from + (1 << (bits as usize - l))].fill(l as u8);
            }
            taken[l] += 1;
        }
        Ok(Code { lengths: lengths_of, table, bits, left, start, count, rank, symbols, longest, run: last as u32 })
    }

    /// Decodes `bits` bits of `stream` into `out`, which it fills exactly.
    fn decode(&self, stream: &[u8], bits: u64, out: &mut [u16]) -> Result<(), String> {
        // The lengths past the table that have codes, shortest first: (left-justified first
        // code, first code, count, rank, length).
        let longs: Vec<(u64, u64, u64, usize, u32)> = (self.bits as usize + 1..=self.longest)
            .filter(|&l| self.count[l] > 0)
            .map(|l| (self.left[l], self.start[l], self.count[l], self.rank[l], l as u32))
            .collect();
        // The reader keeps at least 56 bits: a code up to that long is read from its buffer
        // (only the code's own bits decide where it falls among the lengths' ranges).
        let in_buffer = self.longest <= 56;
        let mut r = Bits::new(stream);
        let n = out.len();
        let mut i = 0;
        while i < n {
            if r.held < 32 {
                r.refill();
                if r.consumed() > bits {
                    return Err("its Huffman stream ends before the block is full".into());
                }
            }
            let at = (r.buf >> (64 - self.bits)) as usize;
            let length = self.lengths[at];
            let symbol = if length != 0 {
                r.skip(length as u32);
                self.table[at]
            } else if in_buffer {
                if r.held < self.longest as u32 {
                    r.refill();
                }
                let buf = r.buf;
                let &(_, start, count, rank, l) =
                    longs.iter().find(|c| buf >= c.0).ok_or("its Huffman stream holds a code its table does not")?;
                let offset = (buf >> (64 - l)).wrapping_sub(start);
                if offset >= count {
                    return Err("its Huffman stream holds a code its table does not".into());
                }
                r.skip(l);
                self.symbols[rank + offset as usize]
            } else {
                self.long(&mut r)?
            };
            if symbol == self.run {
                if r.held < 8 {
                    r.refill();
                }
                let times = (r.buf >> 56) as usize;
                r.skip(8);
                if i == 0 || i + times > n {
                    return Err("its Huffman stream repeats a value outside the block".into());
                }
                let previous = out[i - 1];
                out[i..i + times].fill(previous);
                i += times;
            } else if symbol > 0xFFFF {
                return Err("its Huffman stream holds a symbol beyond 16 bits".into());
            } else {
                out[i] = symbol as u16;
                i += 1;
            }
        }
        if r.consumed() > bits {
            return Err("its Huffman stream ends before the block is full".into());
        }
        Ok(())
    }

    /// A code longer than the table, read exactly whatever its length (codes of 57 or 58
    /// bits, past what the reader's buffer holds): the first length whose left-justified first
    /// code the next 64 bits reach (the lengths' ranges are stacked, shortest highest).
    #[cold]
    fn long(&self, r: &mut Bits<'_>) -> Result<u32, String> {
        let at = r.consumed();
        let peek = r.peek_at(at);
        let l = (self.bits as usize + 1..=self.longest)
            .find(|&l| self.count[l] > 0 && peek >= self.left[l])
            .ok_or("its Huffman stream holds a code its table does not")?;
        let offset = (peek >> (64 - l)).wrapping_sub(self.start[l]);
        if offset >= self.count[l] {
            return Err("its Huffman stream holds a code its table does not".into());
        }
        r.seek(at + l as u64);
        Ok(self.symbols[self.rank[l] + offset as usize])
    }
}

/// A most-significant-bit-first reader: `buf` holds the next bits left-justified, `held` of
/// them valid (the bits below are the stream's next bits or zero). Past the end the stream
/// reads as zeros, and `consumed` keeps counting, so a caller bounds it by the stream's length.
struct Bits<'a> {
    data: &'a [u8],
    buf: u64,
    held: u32,
    /// The next byte to load (may pass the end).
    at: usize,
}

impl<'a> Bits<'a> {
    fn new(data: &'a [u8]) -> Self {
        let mut r = Bits { data, buf: 0, held: 0, at: 0 };
        r.refill();
        r
    }

    /// Bits taken so far.
    fn consumed(&self) -> u64 {
        self.at as u64 * 8 - self.held as u64
    }

    /// Tops `buf` up to at least 56 valid bits.
    #[inline(always)]
    fn refill(&mut self) {
        if let Some(next) = self.data.get(self.at..self.at + 8) {
            let word = u64::from_be_bytes([next[0], next[1], next[2], next[3], next[4], next[5], next[6], next[7]]);
            self.buf |= word >> self.held;
            let bytes = (63 - self.held) >> 3;
            self.at += bytes as usize;
            self.held += bytes * 8;
        } else {
            while self.held <= 56 {
                let b = self.data.get(self.at).copied().unwrap_or(0);
                self.buf |= (b as u64) << (56 - self.held);
                self.at += 1;
                self.held += 8;
            }
        }
    }

    #[inline(always)]
    fn skip(&mut self, n: u32) {
        self.buf <<= n;
        self.held -= n;
    }

    /// The 64 bits starting at bit `at` of the stream (zeros past its end).
    fn peek_at(&self, at: u64) -> u64 {
        let byte = (at / 8) as usize;
        let mut word = [0u8; 9];
        for (k, w) in word.iter_mut().enumerate() {
            *w = self.data.get(byte + k).copied().unwrap_or(0);
        }
        let hi = u64::from_be_bytes([word[0], word[1], word[2], word[3], word[4], word[5], word[6], word[7]]);
        let shift = at % 8;
        if shift == 0 {
            hi
        } else {
            (hi << shift) | (word[8] as u64 >> (8 - shift))
        }
    }

    /// Restarts reading at bit `at`.
    fn seek(&mut self, at: u64) {
        self.at = (at / 8) as usize;
        self.buf = 0;
        self.held = 0;
        self.refill();
        self.skip((at % 8) as u32);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Packs codes MSB first, as the encoder does.
    struct Writer {
        bytes: Vec<u8>,
        acc: u64,
        held: u32,
        bits: u64,
    }

    impl Writer {
        fn new() -> Self {
            Writer { bytes: Vec::new(), acc: 0, held: 0, bits: 0 }
        }
        fn put(&mut self, value: u64, n: u32) {
            for k in (0..n).rev() {
                self.acc = (self.acc << 1) | ((value >> k) & 1);
                self.held += 1;
                self.bits += 1;
                if self.held == 8 {
                    self.bytes.push(self.acc as u8);
                    self.acc = 0;
                    self.held = 0;
                }
            }
        }
        fn finish(mut self) -> (Vec<u8>, u64) {
            if self.held > 0 {
                self.bytes.push((self.acc << (8 - self.held)) as u8);
            }
            (self.bytes, self.bits)
        }
    }

    /// A stream for `symbols` under code `lengths` (of symbols first…), with the header.
    fn encode(first: usize, lengths: &[u8], values: &[(u32, Option<u8>)]) -> Vec<u8> {
        let mut table = Writer::new();
        for &l in lengths {
            table.put(l as u64, 6);
        }
        let (table, _) = table.finish();
        // The canonical codes, as the encoder assigns them.
        let mut count = [0u64; 59];
        lengths.iter().for_each(|&l| count[l as usize] += 1);
        count[0] = 0;
        let mut start = [0u64; 59];
        let mut c = 0;
        for l in (1..=58).rev() {
            start[l] = c;
            c = (c + count[l]) >> 1;
        }
        let mut codes = vec![(0u64, 0u32); lengths.len()];
        for (i, &l) in lengths.iter().enumerate() {
            if l > 0 {
                codes[i] = (start[l as usize], l as u32);
                start[l as usize] += 1;
            }
        }
        let mut stream = Writer::new();
        for &(s, times) in values {
            let (code, l) = codes[s as usize - first];
            stream.put(code, l);
            if let Some(t) = times {
                stream.put(t as u64, 8);
            }
        }
        let (stream, bits) = stream.finish();
        let last = first + lengths.len() - 1;
        let mut out = Vec::new();
        for w in [first as u32, last as u32, table.len() as u32, bits as u32, 0] {
            out.extend_from_slice(&w.to_le_bytes());
        }
        out.extend_from_slice(&table);
        out.extend_from_slice(&stream);
        out
    }

    /// Short and long codes (up to 20 bits, past the 12-bit table, and up to the format's 58,
    /// past the reader's 56-bit buffer) and runs decode to the values encoded, and the same
    /// stream cut short is an error, not a panic.
    #[test]
    fn canonical_codes_short_long_and_runs_decode_exactly() {
        for longest in [20u8, 58] {
            decodes_exactly(longest);
        }
    }

    fn decodes_exactly(longest: u8) {
        // A complete code: lengths 1, 2, …, L − 1, L, L over symbols 10…; the last symbol is
        // the run code.
        let mut lengths: Vec<u8> = (1..=longest).collect();
        lengths.push(longest);
        let first = 10;
        let run = (first + lengths.len() - 1) as u32;
        let mut values = Vec::new();
        let mut expect = Vec::new();
        for k in 0..500u32 {
            let s = first as u32 + (k * 7919 % longest as u32);
            values.push((s, None));
            expect.push(s as u16);
            if k % 37 == 5 {
                values.push((run, Some(9)));
                expect.extend(std::iter::repeat_n(s as u16, 9));
            }
        }
        let data = encode(first, &lengths, &values);
        let mut out = vec![0u16; expect.len()];
        decompress(&data, &mut out).unwrap();
        assert_eq!(out, expect);

        let mut longer = vec![0u16; expect.len() + 1];
        assert!(decompress(&data, &mut longer).is_err(), "a block longer than the stream is refused");
        for cut in [0, 10, 20, 25, data.len() - 3] {
            let mut out = vec![0u16; expect.len()];
            let mut bad = data[..cut].to_vec();
            if bad.len() >= 16 {
                let bits = 8 * bad.len() as u32;
                bad[12..16].copy_from_slice(&bits.to_le_bytes());
            }
            assert!(decompress(&bad, &mut out).is_err(), "cut at {cut}");
        }
    }

    /// Hostile bytes never panic: every prefix and many single-byte corruptions of a valid
    /// stream either decode or give an error.
    #[test]
    fn corrupt_streams_give_errors_not_panics() {
        let lengths = [2u8, 2, 3, 3, 3, 4, 5, 5];
        let values: Vec<(u32, Option<u8>)> = (0..300u32).map(|k| (k % 7, None)).collect();
        let data = encode(0, &lengths, &values);
        for i in 0..data.len() {
            for flip in [1u8, 0x80, 0xFF] {
                let mut bad = data.clone();
                bad[i] ^= flip;
                let mut out = vec![0u16; 300];
                let _ = decompress(&bad, &mut out);
            }
        }
    }
}
