//! Fast, deterministic float formatting for the map writers.
//!
//! Every coordinate is rounded to [`DECIMALS`] decimals (0.0001 map units) with
//! integer arithmetic: `t = v * 10^4`, rounded half away from zero via an exact
//! truncation (`t as i64` and `t - trunc(t)`, both exact in IEEE-754 for the range
//! used), then written digit by digit. No `format!`, no libm call, so the output is
//! the same bytes on x86_64, aarch64 and wasm32. Trailing zeros and a trailing `.`
//! are trimmed and a value that rounds to zero is written `0` (never `-0`).

/// Decimals kept: 4, i.e. 0.0001 map units.
pub const DECIMALS: u32 = 4;

/// 10^DECIMALS.
const SCALE: i64 = 10_i64.pow(DECIMALS);

/// Largest magnitude the fast path formats. Larger values (and non-finite ones)
/// cannot occur in a valid level (the Quake III world is +-65536) and go through
/// [`push_f64_slow`].
pub const FAST_LIMIT: f64 = 1e12;

/// Two ASCII digits for every value 0..100.
const DIGITS2: &[u8; 200] = b"\
0001020304050607080910111213141516171819\
2021222324252627282930313233343536373839\
4041424344454647484950515253545556575859\
6061626364656667686970717273747576777879\
8081828384858687888990919293949596979899";

/// `v` rounded to [`DECIMALS`] decimals as the integer `round(v * 10^DECIMALS)`,
/// half away from zero. `v` must satisfy `|v| <= FAST_LIMIT`.
#[inline]
pub(crate) fn scaled(v: f64) -> i64 {
    let t = v * SCALE as f64;
    // |t| <= 1e16 fits an i64; `as` truncates toward zero, and for |t| < 2^52 the
    // fraction `t - trunc(t)` is exact; above that every double is an integer.
    let i = t as i64;
    let f = t - i as f64;
    // Without branches: a coordinate's fraction is as likely above a half as below.
    i + i64::from(f >= 0.5) - i64::from(f <= -0.5)
}

/// The value that [`push_f64`] writes for `v`, as the reader of the text gets it back:
/// `v` rounded to [`DECIMALS`] decimals (the nearest double to that decimal).
/// `v` must satisfy `|v| <= FAST_LIMIT`.
#[inline]
pub fn written(v: f64) -> f64 {
    // round(v * 10^4) is an integer below 2^53 here; dividing it by 10^4 is correctly
    // rounded, as a decimal reader's result is.
    scaled(v) as f64 / SCALE as f64
}

/// Write the unsigned integer `n` (ASCII, no leading zeros) so that it ends just
/// before `buf[end]`, returning the index of its first digit.
#[inline]
fn write_u64_back(buf: &mut [u8], end: usize, mut n: u64) -> usize {
    let mut pos = end;
    while n >= 100 {
        let d = (n % 100) as usize * 2;
        n /= 100;
        pos -= 2;
        buf[pos] = DIGITS2[d];
        buf[pos + 1] = DIGITS2[d + 1];
    }
    if n >= 10 {
        let d = n as usize * 2;
        pos -= 2;
        buf[pos] = DIGITS2[d];
        buf[pos + 1] = DIGITS2[d + 1];
    } else {
        pos -= 1;
        buf[pos] = b'0' + n as u8;
    }
    pos
}

/// Room [`write_f64`] needs after its position: the longest number it writes is 19
/// bytes (`-` + 13 digits + `.` + 4 decimals), and it copies a fixed 24-byte window.
pub const MAX_LEN: usize = 24;

/// Write `v` as [`push_f64`] does into `buf` at `pos`, returning the position after it.
/// `buf` must have at least [`MAX_LEN`] bytes from `pos` (bytes after the returned
/// position may be overwritten). `v` must be finite with `|v| <= FAST_LIMIT`; other
/// values return `None` and write nothing (use [`push_f64`] for those).
#[inline]
pub fn write_f64(buf: &mut [u8], pos: usize, v: f64) -> Option<usize> {
    if v.is_nan() || v.abs() > FAST_LIMIT {
        return None;
    }
    let r = scaled(v);
    let a = r.unsigned_abs();
    let int = a / SCALE as u64;
    let frac = (a % SCALE as u64) as usize;
    // Integer digits end at DOT; the fraction follows. The 24-byte window starting
    // at the first byte is copied out whole.
    const DOT: usize = 16;
    let mut tmp = [0u8; DOT + MAX_LEN];
    let mut start = write_u64_back(&mut tmp, DOT, int);
    if r < 0 {
        start -= 1;
        tmp[start] = b'-';
    }
    let end = if frac == 0 {
        DOT
    } else {
        let hi = frac / 100 * 2;
        let lo = frac % 100 * 2;
        tmp[DOT] = b'.';
        tmp[DOT + 1] = DIGITS2[hi];
        tmp[DOT + 2] = DIGITS2[hi + 1];
        tmp[DOT + 3] = DIGITS2[lo];
        tmp[DOT + 4] = DIGITS2[lo + 1];
        let zeros = if frac.is_multiple_of(1000) {
            3
        } else if frac.is_multiple_of(100) {
            2
        } else {
            usize::from(frac.is_multiple_of(10))
        };
        DOT + 5 - zeros
    };
    buf[pos..pos + MAX_LEN].copy_from_slice(&tmp[start..start + MAX_LEN]);
    Some(pos + end - start)
}

/// Append `v` rounded to [`DECIMALS`] decimals, e.g. `1.5`, `-1.25`, `0`, `123456.7892`.
///
/// Non-finite values and values beyond +-[`FAST_LIMIT`] cannot occur in a valid
/// level; they trip a `debug_assert` and are written by [`push_f64_slow`].
#[inline]
pub fn push_f64(out: &mut Vec<u8>, v: f64) {
    let mut buf = [0u8; MAX_LEN];
    match write_f64(&mut buf, 0, v) {
        Some(n) => out.extend_from_slice(&buf[..n]),
        None => push_f64_slow(out, v),
    }
}

/// The slow path for values the fast path does not take: finite values beyond
/// +-[`FAST_LIMIT`] are written with Rust's exact decimal formatting at
/// [`DECIMALS`] decimals (then trimmed like the fast path); non-finite values are
/// written `NaN`, `inf` or `-inf` so that a broken level is plainly visible in the
/// file instead of silently becoming a number.
#[cold]
#[inline(never)]
pub fn push_f64_slow(out: &mut Vec<u8>, v: f64) {
    debug_assert!(v.is_finite() && v.abs() > FAST_LIMIT, "push_f64: {v} cannot occur in a valid level");
    if !v.is_finite() {
        out.extend_from_slice(format!("{v}").as_bytes());
        return;
    }
    let s = format!("{v:.prec$}", prec = DECIMALS as usize);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    out.extend_from_slice(s.as_bytes());
}

/// Append an unsigned integer.
#[inline]
pub fn push_usize(out: &mut Vec<u8>, n: usize) {
    let mut buf = [0u8; 24];
    let start = write_u64_back(&mut buf, 24, n as u64);
    out.extend_from_slice(&buf[start..]);
}

/// Bytes [`put_scaled`] writes for `r`, a value's [`scaled`] integer.
#[inline]
pub(crate) fn scaled_len(r: i64) -> usize {
    let a = r.unsigned_abs();
    let frac = a % SCALE as u64;
    let decimals = if frac == 0 {
        0
    } else if frac.is_multiple_of(1000) {
        2
    } else if frac.is_multiple_of(100) {
        3
    } else if frac.is_multiple_of(10) {
        4
    } else {
        5
    };
    usize::from(r < 0) + digits(a / SCALE as u64) + decimals
}

/// Decimal digits of `n` (1 for 0).
#[inline]
fn digits(n: u64) -> usize {
    n.checked_ilog10().map_or(1, |d| d as usize + 1)
}

/// Write the value whose [`scaled`] integer is `r` at the start of `out`, the same bytes
/// as [`write_f64`] of it, in exactly [`scaled_len`]`(r)` bytes (`out` has at least
/// those), and return that length. For text laid out before it is written (the Torque
/// pieces, written straight into their zip entries). Whole parts under 10,000 (every
/// local coordinate of a piece) are written from the digit pairs without a loop, and
/// every store has a fixed size (no copy of a variable length).
#[inline]
pub(crate) fn put_scaled(out: &mut [u8], r: i64) -> usize {
    let a = r.unsigned_abs();
    let int = a / SCALE as u64;
    let frac = (a % SCALE as u64) as usize;
    let mut pos = 0;
    if r < 0 {
        out[0] = b'-';
        pos = 1;
    }
    pos = put_whole(out, pos, int);
    if frac != 0 {
        let hi = frac / 100 * 2;
        let lo = frac % 100 * 2;
        let d = [b'.', DIGITS2[hi], DIGITS2[hi + 1], DIGITS2[lo], DIGITS2[lo + 1]];
        // The dot and one to four decimals, trailing zeros trimmed.
        pos += if frac.is_multiple_of(1000) {
            out[pos..pos + 2].copy_from_slice(&d[..2]);
            2
        } else if frac.is_multiple_of(100) {
            out[pos..pos + 3].copy_from_slice(&d[..3]);
            3
        } else if frac.is_multiple_of(10) {
            out[pos..pos + 4].copy_from_slice(&d[..4]);
            4
        } else {
            out[pos..pos + 5].copy_from_slice(&d);
            5
        };
    }
    pos
}

/// Write the whole number `n` at `out[pos..]` (no leading zeros), returning the position
/// after it.
#[inline]
fn put_whole(out: &mut [u8], pos: usize, n: u64) -> usize {
    if n < 10 {
        out[pos] = b'0' + n as u8;
        pos + 1
    } else if n < 100 {
        let d = n as usize * 2;
        out[pos..pos + 2].copy_from_slice(&DIGITS2[d..d + 2]);
        pos + 2
    } else if n < 1000 {
        let d = (n % 100) as usize * 2;
        out[pos] = b'0' + (n / 100) as u8;
        out[pos + 1..pos + 3].copy_from_slice(&DIGITS2[d..d + 2]);
        pos + 3
    } else if n < 10_000 {
        let (h, l) = ((n / 100) as usize * 2, (n % 100) as usize * 2);
        out[pos..pos + 2].copy_from_slice(&DIGITS2[h..h + 2]);
        out[pos + 2..pos + 4].copy_from_slice(&DIGITS2[l..l + 2]);
        pos + 4
    } else {
        let end = pos + digits(n);
        let start = write_u64_back(out, end, n);
        debug_assert_eq!(start, pos);
        end
    }
}

/// `v` formatted as by [`push_f64`], as a `String` (for the non-hot paths).
pub fn f64_string(v: f64) -> String {
    let mut out = Vec::with_capacity(24);
    push_f64(&mut out, v);
    // Only ASCII digits, '-', '.', and the slow path's ASCII words are written.
    String::from_utf8_lossy(&out).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(v: f64) -> String {
        f64_string(v)
    }

    #[test]
    fn zeros() {
        assert_eq!(s(0.0), "0");
        assert_eq!(s(-0.0), "0");
    }

    #[test]
    fn simple_values() {
        assert_eq!(s(1.5), "1.5");
        assert_eq!(s(-1.25), "-1.25");
        assert_eq!(s(1.0), "1");
        assert_eq!(s(-7.0), "-7");
        assert_eq!(s(10.0), "10");
        assert_eq!(s(100.0), "100");
        assert_eq!(s(0.5), "0.5");
        assert_eq!(s(-0.0625), "-0.0625");
        assert_eq!(s(0.0001), "0.0001");
        assert_eq!(s(65536.0), "65536");
        assert_eq!(s(-65536.0), "-65536");
        assert_eq!(s(134217728.0), "134217728");
    }

    #[test]
    fn rounding() {
        // 0.00005 * 10^4 is 0.5 in doubles: half away from zero.
        assert_eq!(s(0.00005), "0.0001");
        assert_eq!(s(-0.00005), "-0.0001");
        assert_eq!(s(0.000049), "0");
        assert_eq!(s(123456.78919), "123456.7892");
        assert_eq!(s(-123456.78919), "-123456.7892");
        assert_eq!(s(1.99999), "2");
        assert_eq!(s(-9.99996), "-10");
        assert_eq!(s(0.12344), "0.1234");
        assert_eq!(s(2.10004), "2.1");
    }

    #[test]
    fn negative_small_values_round_to_plain_zero() {
        assert_eq!(s(-0.00001), "0");
        assert_eq!(s(-0.0000499), "0");
        assert_eq!(s(-1e-300), "0");
        assert_eq!(s(1e-300), "0");
    }

    #[test]
    fn edge_of_the_fast_path() {
        assert_eq!(s(FAST_LIMIT), "1000000000000");
        assert_eq!(s(-FAST_LIMIT), "-1000000000000");
        assert_eq!(s(999_999_999_999.5), "999999999999.5");
    }

    #[test]
    fn agrees_with_std_formatting_away_from_ties() {
        // Deterministic pseudo-random values; skip near-ties where decimal and
        // binary rounding may legitimately differ.
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0e5;
            let t = v * 1e4;
            if (t - t.trunc()).abs() > 0.499 && (t - t.trunc()).abs() < 0.501 {
                continue;
            }
            let std = format!("{v:.4}");
            let std = std.trim_end_matches('0').trim_end_matches('.');
            let std = if std == "-0" { "0" } else { std };
            assert_eq!(s(v), std, "{v}");
        }
    }

    #[test]
    fn written_is_what_the_text_reads_back() {
        for v in [0.0, -0.0, 1.23456, -1.23455, 4095.99996, -3.00005, 1e-9, 123.4] {
            let text = s(v);
            assert_eq!(written(v), text.parse::<f64>().unwrap(), "{v} -> {text}");
        }
    }

    #[test]
    fn laid_out_numbers_are_the_formatters_bytes() {
        let mut x: u64 = 0x2545_F491_4F6C_DD1D;
        let mut values = vec![0.0, -0.0, 1.0, -1.0, 0.5, -0.0625, 0.0001, -0.0001, 9999.9999, 4096.0, -10.0];
        values.extend([1e11 + 0.25, -999_999_999_999.5, 0.001, 0.01, 0.1, 123.4, -123.45, 12.345]);
        // Each width of the whole part, and either side of 10,000 (the digit pairs' end).
        values.extend([
            9.5,
            10.0,
            -99.25,
            100.0,
            999.0001,
            -1000.5,
            9999.0,
            10_000.0,
            -10_000.000_1,
            99_999.99,
        ]);
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = ((x >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0e4;
            // Whole numbers, tenths, hundredths, thousandths and ten-thousandths.
            values.push((v * 10f64.powi((x % 5) as i32)).round() / 10f64.powi((x % 5) as i32));
            values.push(v);
        }
        for v in values {
            let mut want = Vec::new();
            push_f64(&mut want, v);
            let r = scaled(written(v));
            assert_eq!(r, scaled(v), "{v}");
            let mut got = [b'#'; MAX_LEN];
            let n = put_scaled(&mut got, r);
            assert_eq!(n, scaled_len(r), "{v}");
            assert_eq!(&got[..n], want.as_slice(), "{v}");
            assert!(got[n..].iter().all(|&b| b == b'#'), "{v}: nothing written after");
        }
    }

    #[test]
    fn integers() {
        let mut out = Vec::new();
        push_usize(&mut out, 0);
        out.push(b' ');
        push_usize(&mut out, 134_217_728);
        out.push(b' ');
        push_usize(&mut out, 7);
        assert_eq!(out, b"0 134217728 7");
    }

    #[cfg(not(debug_assertions))]
    #[test]
    fn slow_path_is_visible() {
        assert_eq!(s(f64::NAN), "NaN");
        assert_eq!(s(f64::INFINITY), "inf");
        assert_eq!(s(2.5e12), "2500000000000");
    }

    #[cfg(debug_assertions)]
    #[test]
    #[should_panic(expected = "cannot occur in a valid level")]
    fn slow_path_asserts_in_debug() {
        let _ = s(f64::NAN);
    }
}
