//! Seeded mutations of an input, shared by the reader robustness run (`corpus_read.rs`)
//! and the fuzz targets' smoke run (`fuzz_smoke.rs`): truncation, bit flips, dropped,
//! repeated and swapped lines, nasty values, very long lines and random bytes. The same
//! seed gives the same mutants on every run and machine.

/// splitmix64: a tiny seeded generator, so every run mutates the same way.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 { 0 } else { (self.next() % n as u64) as usize }
    }
}

/// Byte ranges of the lines of `b` (without their `\n`).
fn lines(b: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for (i, &c) in b.iter().enumerate() {
        if c == b'\n' {
            out.push((start, i));
            start = i + 1;
        }
    }
    if start < b.len() {
        out.push((start, b.len()));
    }
    out
}

const NASTY: &[&[u8]] = &[
    b"NaN",
    b"nan",
    b"inf",
    b"-inf",
    b"1e308",
    b"-1e400",
    b"99999999999999999999999",
    b"-2147483649",
    b"4294967296",
    b"0",
    b"-1",
    b"32767",
    b"",
    b"\0",
    b"\xff\xfe",
    b"0\nSECTION\n2\nENTITIES",
    b"0\nINSERT\n2\nX\n70\n30000\n71\n30000",
    b"0\nPOLYLINE\n70\n16\n71\n30000\n72\n30000",
    b"0\nBLOCK\n2\nX\n0\nINSERT\n2\nX\n0\nENDBLK",
    b"element vertex 4294967295",
    b"property list uint uint vertex_indices",
    b"f 1 2 -99999",
    b"outer loop",
];

/// One deterministic mutation of `base`.
pub fn mutate(base: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut b = base.to_vec();
    let ls = lines(&b);
    match rng.below(9) {
        0 => b.truncate(rng.below(b.len() + 1)),
        1 => {
            for _ in 0..1 + rng.below(8) {
                if !b.is_empty() {
                    let i = rng.below(b.len());
                    b[i] ^= 1 << rng.below(8);
                }
            }
        }
        2 if !ls.is_empty() => {
            let (s, e) = ls[rng.below(ls.len())];
            b.drain(s..(e + 1).min(b.len()));
        }
        3 if !ls.is_empty() => {
            let (s, e) = ls[rng.below(ls.len())];
            let line = b[s..(e + 1).min(b.len())].to_vec();
            for _ in 0..1 + rng.below(3) {
                b.splice(s..s, line.iter().copied());
            }
        }
        4 | 5 if !ls.is_empty() => {
            // Replace a line with something nasty.
            let (s, e) = ls[rng.below(ls.len())];
            let nasty = NASTY[rng.below(NASTY.len())];
            b.splice(s..e, nasty.iter().copied());
        }
        6 => {
            // A very long line.
            let at = ls.get(rng.below(ls.len() + 1)).map_or(b.len(), |l| l.0);
            let fill = b"9x .\t"[rng.below(5)];
            let long = vec![fill; 50_000 + rng.below(100_000)];
            b.splice(at..at, long.into_iter().chain(*b"\n"));
        }
        7 if ls.len() >= 2 => {
            // Swap two lines.
            let (i, j) = (rng.below(ls.len()), rng.below(ls.len()));
            let (a, c) = (ls[i.min(j)], ls[i.max(j)]);
            if a != c {
                let mut out = b[..a.0].to_vec();
                out.extend_from_slice(&b[c.0..c.1]);
                out.extend_from_slice(&b[a.1..c.0]);
                out.extend_from_slice(&b[a.0..a.1]);
                out.extend_from_slice(&b[c.1..]);
                b = out;
            }
        }
        _ => {
            // Overwrite a few bytes with random ones (binary formats).
            let n = 1 + rng.below(8);
            let at = rng.below(b.len() + 1);
            for k in 0..n {
                let v = (rng.next() & 0xff) as u8;
                if at + k < b.len() {
                    b[at + k] = v;
                } else {
                    b.push(v);
                }
            }
        }
    }
    b
}
