//! Fixed point's arithmetic for 32-bit ARM, where a 64-bit division is a library call (and
//! the Cortex-M0 has no 64-bit product, no divide and no `CLZ`): products from 16-bit halves,
//! quotients and square roots by tables refined by a Newton step and corrected exactly, sums
//! saturating in 32 bits, and the slab test's box slack as a shift. Every routine but the
//! slack gives the bits the other targets' direct forms give (the slack is a bound of their
//! product); the tests in `num::fixed` check each against them on the host.

#[cfg(any(test, armv6m))]
use super::saturate;
use super::{Fixed, FRAC, LOWEST_RAW};
use crate::num::Real;

/// `a b = hh 2^32 + (m1 + m2) 2^16 + ll` from 16-bit halves (high halves signed, low halves
/// unsigned): `|hh| <= 2^30`, `|m1|, |m2| < 2^31` (`|ah bl| <= 2^15 (2^16 - 1)`), and `ll` is
/// the unsigned product of the low halves, returned as its bits.
#[cfg(any(test, armv6m))]
#[inline]
pub(super) fn partial_products(a: i32, b: i32) -> [i32; 4] {
    let (ah, al) = (a >> 16, a & 0xFFFF);
    let (bh, bl) = (b >> 16, b & 0xFFFF);
    [
        ah * bh,
        ah * bl,
        al * bh,
        ((al as u32) * (bl as u32)) as i32,
    ]
}

/// The rounded, saturated product from [`partial_products`], in 32-bit arithmetic whenever
/// the result fits (which is almost always): with `F = FRAC`, `k = F - 16`, `m = m' 2^k + r`
/// (`0 <= r < 2^k`) and `ll = llh 2^16 + lll`,
/// `a b + 2^(F-1) = hh 2^32 + (m1' + m2') 2^F + (r1 + r2 + llh + 2^(k-1)) 2^16 + lll`, and
/// `lll < 2^16` cannot carry past bit `F`, so the result is
/// `hh 2^(32-F) + m1' + m2' + ((r1 + r2 + llh + 2^(k-1)) >> k)`.
#[cfg(any(test, armv6m))]
#[inline]
pub(super) fn mul_from_partials(hh: i32, m1: i32, m2: i32, ll: u32) -> i32 {
    const K: u32 = FRAC - 16;
    const MASK: i32 = (1 << K) - 1;
    // |hh 2^(32-F)| < 2^31 - 2^29 here, and the other terms add less than 2^(32-k) + 2^16.
    const FAST: i32 = (1 << (FRAC - 1)) - (1 << (FRAC - 3));
    if hh > -FAST && hh < FAST {
        let low = (m1 & MASK) + (m2 & MASK) + (ll >> 16) as i32 + (1 << (K - 1));
        (hh << (32 - FRAC)) + (m1 >> K) + (m2 >> K) + (low >> K)
    } else {
        let exact = ((hh as i64) << 32) + ((m1 as i64 + m2 as i64) << 16) + ll as i64;
        saturate((exact + (1 << (FRAC - 1))) >> FRAC)
    }
}

/// `n / d` for `d > 0` and `n < d 2^31` (a quotient below 2^31). On 32-bit ARM a 64-bit
/// division is a call of `compiler_builtins`; the Cortex-M0, which has no divide
/// instruction at all, took about 350 instructions a quotient there (two calls of its
/// software 32-bit one), a quarter of a fixed-point render. This one multiplies instead:
/// the reciprocal of the normalised divisor read off a table between its entries and
/// refined by one Newton step, the quotient from it, then the exact remainder moves the
/// estimate onto the quotient. The estimate decides only how many correction steps run (at
/// most a few, `the_short_quotient_is_the_exact_quotient`), never the result.
#[cfg(any(test, arm32))]
#[inline(never)]
pub(super) fn short_quotient(n: u64, d: u32) -> u32 {
    short_quotient_steps(n, d).0
}

/// [`short_quotient`] and the correction steps it took.
#[cfg(any(test, arm32))]
#[inline(always)]
pub(super) fn short_quotient_steps(n: u64, d: u32) -> (u32, u32) {
    if d == 0 {
        return (0, 0);
    }
    // dn = d 2^s in [2^31, 2^32): x = dn / 2^32 in [1/2, 1), and y = 2^31 / x in (2^31, 2^32]
    // is the reciprocal the estimate needs (n / d = (n 2^s / 2^31) y / 2^32).
    let s = leading_zeros(d);
    let dn = d << s;
    // The chord between the table's entries: within 2^-17 of y (1/x bends by at most that
    // over an interval of 2^-9).
    let j = ((dn >> 23) & 0xFF) as usize;
    let (lo, hi) = (RECIPROCALS[j + 1], RECIPROCALS[j]);
    let t = (dn >> 7) & 0xFFFF;
    let mut y = hi - ((((hi - lo) >> 8) * t) >> 8);
    // Newton: y' = y (2 - x y) = y + y e with e = (2^63 - dn y) / 2^63, which squares the
    // error. |e| < 2^-16, so e 2^31 fits 16 bits and y e is one 32-bit product.
    let e = ((1u64 << 63).wrapping_sub(product_u32(dn, y)) as i64) >> 32;
    let e = e.clamp(-0x8000, 0x7FFF) as i32;
    let step = e + ((e * ((y - (1 << 31)) >> 16) as i32) >> 15);
    y = (y as i64 + step as i64).clamp(1 << 31, u32::MAX as i64) as u32;
    // The top 32 bits of n 2^s (< 2^63): n >> (31 - s), in 32-bit halves.
    let (nh, nl, k) = ((n >> 32) as u32, n as u32, 31 - s);
    let top = if k == 0 {
        nl
    } else {
        (nh << (32 - k)) | (nl >> k)
    };
    let mut q = (product_u32(top, y) >> 32) as u32;
    let mut steps = 0;
    if d < 1 << 28 {
        // The estimate is off by a few at most, so the remainder lies within ±8 d < 2^31:
        // its low 32 bits are all of it, one 32-bit product (the usual case: divisors
        // below 256). The correction runs in i32 here, not in the i64 of the general case
        // below: one shared i64 loop cost the micro:bit 0.6 % of a fixed-point render.
        let mut r = (n as u32).wrapping_sub(q.wrapping_mul(d)) as i32;
        let d = d as i32;
        while r < 0 {
            q -= 1;
            r += d;
            steps += 1;
        }
        while r >= d {
            q += 1;
            r -= d;
            steps += 1;
        }
        return (q, steps);
    }
    let mut r = n as i64 - product_u32(q, d) as i64;
    while r < 0 {
        q -= 1;
        r += d as i64;
        steps += 1;
    }
    while r >= d as i64 {
        q += 1;
        r -= d as i64;
        steps += 1;
    }
    (q, steps)
}

/// The shift `k` with `x m` rounded at most `(x >> k) + 1` for every `x ≥ 0`, where
/// `m = |inv| · BOX_SLACK`: `m` in steps is |inv| rounded to an integer (the product by one
/// step is that rounding shift), at most 2^11 (|inv| < 2^31 steps), and lies at or below
/// 2^p with p = ceil(log2 m), so k = FRAC − p. Rounding `m` up any further (from the
/// reciprocal's leading zeros alone) let boxes grow enough to cost the micro:bit more box
/// tests than it saved.
#[cfg(any(test, arm32))]
#[inline(always)]
pub(super) fn slack_shift(inv: Fixed) -> u32 {
    let m = (inv.abs().to_bits() as u32 + (1 << (FRAC - 1))) >> FRAC;
    match m {
        0 => 31,
        1 => FRAC,
        m => FRAC.saturating_sub(32 - leading_zeros(m - 1)),
    }
}

/// `(x >> k) + 1` for `x ≥ 0`, an upper bound of the product [`slack_shift`] stands for.
#[cfg(any(test, arm32))]
#[inline(always)]
pub(super) fn shifted_slack(x: Fixed, k: u32) -> Fixed {
    Fixed::from_bits((x.to_bits().max(0) >> k.min(31)) + 1)
}

/// `d.leading_zeros()` for `d > 0`: the instruction where the target has one.
#[cfg(any(test, arm32))]
#[inline(always)]
pub(super) fn leading_zeros(d: u32) -> u32 {
    #[cfg(armv6m)]
    {
        leading_zeros_by_compares(d)
    }
    #[cfg(not(armv6m))]
    {
        d.leading_zeros()
    }
}

/// `d.leading_zeros()` for `d > 0` in five compares: the Cortex-M0 has no `CLZ`, and
/// `__clzsi2` is a call of about 34 instructions.
#[cfg(any(test, armv6m))]
#[inline(always)]
pub(super) fn leading_zeros_by_compares(mut d: u32) -> u32 {
    // Written out: at opt-level "s" a loop over the shifts stays a loop.
    let mut n = 0;
    if d < 1 << 16 {
        n += 16;
        d <<= 16;
    }
    if d < 1 << 24 {
        n += 8;
        d <<= 8;
    }
    if d < 1 << 28 {
        n += 4;
        d <<= 4;
    }
    if d < 1 << 30 {
        n += 2;
        d <<= 2;
    }
    if d < 1 << 31 {
        n += 1;
    }
    n
}

/// `2^40 / (256 + j)`, the reciprocal `y` of [`short_quotient_steps`] at `x = 1/2 + j / 512`
/// (the first, 2^32, held as `u32::MAX`).
#[cfg(any(test, arm32))]
pub(super) const RECIPROCALS: [u32; 257] = {
    let mut t = [0u32; 257];
    let mut j = 0;
    while j < 257 {
        let y = (1u64 << 40) / (256 + j as u64);
        t[j] = if y > u32::MAX as u64 {
            u32::MAX
        } else {
            y as u32
        };
        j += 1;
    }
    t
};

/// The exact product of two `u32`, from 16-bit halves where the target has only a 32-bit
/// multiply (see [`wide_mul`]).
#[cfg(any(test, arm32))]
#[inline(always)]
pub(super) fn product_u32(a: u32, b: u32) -> u64 {
    #[cfg(armv6m)]
    {
        product_from_halves(a, b)
    }
    #[cfg(not(armv6m))]
    {
        a as u64 * b as u64
    }
}

/// `a b` from four 16-bit products, each of which fits 32 bits.
#[cfg(any(test, armv6m))]
#[inline(always)]
pub(super) fn product_from_halves(a: u32, b: u32) -> u64 {
    let (ah, al, bh, bl) = (a >> 16, a & 0xFFFF, b >> 16, b & 0xFFFF);
    (u64::from(ah * bh) << 32)
        + ((u64::from(ah * bl) + u64::from(al * bh)) << 16)
        + u64::from(al * bl)
}

/// `saturate(a + b)` in 32-bit arithmetic, for 32-bit ARM: i32's saturating sum clamps the
/// exact sum to [i32::MIN, i32::MAX], and lifting i32::MIN by one gives the symmetric range.
/// Through i64 the Cortex-M0 spent a 64-bit sum and two 64-bit compares on every sum; in
/// the web modules the i64 form is the smaller one (their 64 KiB budget).
#[cfg(any(test, arm32))]
#[inline(always)]
pub(super) fn narrow_sum(a: i32, b: i32) -> i32 {
    a.saturating_add(b).max(LOWEST_RAW)
}

/// `saturate(a - b)` in 32-bit arithmetic (see [`narrow_sum`]).
#[cfg(any(test, arm32))]
#[inline(always)]
pub(super) fn narrow_difference(a: i32, b: i32) -> i32 {
    a.saturating_sub(b).max(LOWEST_RAW)
}

/// Floor of the square root of `n < 2^62` by multiplication, for 32-bit ARM, where
/// `isqrt_wide`'s 26 steps took about 500 instructions a root on the Cortex-M0 (8 % of a
/// fixed-point render; 6 % on the M4F). The reciprocal root r of the top word x of `n`
/// shifted by an even count, read off a table between entries and refined by one Newton
/// step, gives the root as x r, and the exact square moves that onto the floor of the root
/// (`isqrt_by_table_is_the_floor_of_the_root`).
#[cfg(any(test, arm32))]
#[inline(never)]
pub(super) fn isqrt_by_table(n: u64) -> u32 {
    isqrt_by_table_steps(n).0
}

/// [`isqrt_by_table`] and the correction steps it took.
#[cfg(any(test, arm32))]
#[inline(always)]
pub(super) fn isqrt_by_table_steps(n: u64) -> (u32, u32) {
    if n == 0 {
        return (0, 0);
    }
    let (nh, nl) = ((n >> 32) as u32, n as u32);
    let zeros = if nh != 0 {
        leading_zeros(nh)
    } else {
        32 + leading_zeros(nl)
    };
    // n 2^e for an even e has its leading one at bit 63 or 62; its top word x (as x / 2^32)
    // lies in [1/4, 1), and root(n) = root(x 2^64) / 2^(e/2) = root(x) 2^32 / 2^(e/2).
    let e = zeros & !1;
    let x = if e >= 32 {
        nl << (e - 32)
    } else if e == 0 {
        nh
    } else {
        (nh << e) | (nl >> (32 - e))
    };
    // r = 1 / root(x) in (1, 2] as r 2^30: the chord between the table's entries, within
    // 2^-18 of it.
    let (j, t, table) = if x < 1 << 31 {
        (((x >> 22) & 0xFF) as usize, (x >> 6) & 0xFFFF, &ROOTS_LOW)
    } else {
        (((x >> 23) & 0xFF) as usize, (x >> 7) & 0xFFFF, &ROOTS_HIGH)
    };
    let (a, b) = (table[j], table[j + 1]);
    let r = a - ((((a - b) >> 8) * t) >> 8);
    // Newton for 1/root: r' = r + r (1 - x r^2) / 2, which squares the error; 1 - x r^2
    // is below 2^-16, so r (1 - x r^2) / 2 is one 32-bit product.
    let r2 = (product_u32(r, r) >> 30).min(u32::MAX as u64) as u32;
    let xr2 = (product_u32(x, r2) >> 32) as i64;
    let e30 = ((1i64 << 30) - xr2).clamp(-0x7FFF, 0x7FFF) as i32;
    let r = (r as i64 + ((((r >> 15) as i32) * e30) >> 16) as i64).clamp(1, u32::MAX as i64) as u32;
    // root(x) 2^32 = (x 2^32) (r 2^30) / 2^30.
    let root = (product_u32(x, r) >> 30).min(u32::MAX as u64) as u32;
    let mut s = root >> (e / 2);
    let mut steps = 0;
    while s > 0 && product_u32(s, s) > n {
        s -= 1;
        steps += 1;
    }
    while product_u32(s + 1, s + 1) <= n {
        s += 1;
        steps += 1;
    }
    (s, steps)
}

/// `root(2^70 / (256 + j))`: 1 / root(x) 2^30 at `x = 1/4 + j / 1024` ([`isqrt_by_table`]).
#[cfg(any(test, arm32))]
pub(super) const ROOTS_LOW: [u32; 257] = reciprocal_roots(70);
/// `root(2^69 / (256 + j))`: 1 / root(x) 2^30 at `x = 1/2 + j / 512`.
#[cfg(any(test, arm32))]
pub(super) const ROOTS_HIGH: [u32; 257] = reciprocal_roots(69);

/// `root(2^power / (256 + j))` for `j` in `0..=256`, saturated to `u32`.
#[cfg(any(test, arm32))]
pub(super) const fn reciprocal_roots(power: u32) -> [u32; 257] {
    let mut t = [0u32; 257];
    let mut j = 0;
    while j < 257 {
        let r = ((1u128 << power) / (256 + j as u128)).isqrt();
        t[j] = if r > u32::MAX as u128 {
            u32::MAX
        } else {
            r as u32
        };
        j += 1;
    }
    t
}
