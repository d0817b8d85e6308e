//! Four `tanhf` at once, each lane the C library's to the bit: the f32 build's hidden layer in one
//! SSE4.1 pass instead of four calls ([`four_neurons`], the f32 twin of [`crate::tanh4`]).
//!
//! What it computes is glibc's `tanhf` (fdlibm's float algorithm, `1 − 2/(t + 2)` for |x| ≥ 1 and
//! `−t/(t + 2)` below, with `t = expm1f(±2|x|)`), with `expm1f` as glibc 2.36 builds it for
//! x86-64: plain C, no fused multiply-add (the float functions have no FMA variant there, unlike
//! `expm1`), the five-coefficient polynomial in Horner's order, `k` by truncation, the result's
//! exponent moved by adding `k` to its bits. The lanes take every branch of the scalar code at
//! once and keep the one their argument takes; each IEEE operation on a lane is the scalar one, so
//! the four results are the scalar ones.
//!
//! It is used only where it has been shown to be the library's `tanhf`: the CPU has SSE4.1, and a
//! check at first use ([`check_against_the_library`]) finds the four-lane results equal to
//! `f32::tanh` on 16,384 arguments across every branch. Elsewhere the caller computes tanh one by
//! one: the results are the same on every path, only the time differs. Every finite lane is covered
//! (tanhf's own branches for |x| ≥ 22, ±1, and below 2⁻⁵⁵, `x·(1 + x)`); a quad with a NaN or ±∞
//! goes the scalar way.

#![allow(unsafe_code)] // SSE4.1 intrinsics, behind the runtime check that the CPU has them

use crate::checked_once::CheckedOnce;
use crate::network::NeuronQuad;
use std::arch::x86_64::*;

// fdlibm's float constants (s_expm1f.c as glibc 2.36 has it), as their bit patterns.
const LN2_HI: f32 = f32::from_bits(0x3f31_7180);
const LN2_LO: f32 = f32::from_bits(0x3717_f7d1);
const INVLN2: f32 = f32::from_bits(0x3fb8_aa3b);
const Q1: f32 = f32::from_bits(0xbd08_8889);
const Q2: f32 = f32::from_bits(0x3ad0_0d01);
const Q3: f32 = f32::from_bits(0xb8a6_70cd);
const Q4: f32 = f32::from_bits(0x3686_7e54);
const Q5: f32 = f32::from_bits(0xb457_edbb);

/// 2⁻⁵⁵: below it tanhf returns `x·(1 + x)` (a branch the lanes take too).
const TINY: f32 = f32::from_bits(0x2400_0000);

static FAST_PATH: CheckedOnce = CheckedOnce::new(check_against_the_library);

/// Whether this CPU has SSE4.1 and the four-lane tanhf equals `f32::tanh` on 16,384 arguments:
/// magnitudes from 2⁻⁵⁵ to 22 in a geometric sweep, both signs, which cross every branch of
/// expm1f (k = 0, −1, −2, −3, 3 to 22, 23 to 56, 57 to 63, and an argument below 2⁻²⁵), and on
/// the branches around it (±0, a subnormal, 2⁻⁵⁶, 22, 10³⁰, the largest float).
pub fn check_against_the_library() -> bool {
    if !is_x86_feature_detected!("sse4.1") {
        return false;
    }
    let (lo, hi) = (f64::from(TINY), 22.0f64);
    let n = 16_384;
    let ratio = (hi / lo).ln() / f64::from(n - 1);
    let mut quad = [0.0f32; 4];
    for i in 0..n {
        let x = ((lo * (ratio * f64::from(i)).exp()) as f32)
            .clamp(TINY, f32::from_bits(22f32.to_bits() - 1));
        let lane = (i % 4) as usize;
        if let Some(q) = quad.get_mut(lane) {
            *q = if i % 3 == 0 { -x } else { x };
        }
        if lane == 3 {
            // SAFETY: the CPU has SSE4.1 (checked above).
            let Some(out) = (unsafe { tanh_lanes_sse41(quad) }) else {
                return false;
            };
            if out
                .iter()
                .zip(&quad)
                .any(|(o, x)| o.to_bits() != x.tanh().to_bits())
            {
                return false;
            }
        }
    }
    let edges = [
        [0.0, -0.0, 1e-45, -TINY / 2.0],
        [22.0, -22.0, 1e30, -f32::MAX],
    ];
    edges.iter().all(|quad| {
        // SAFETY: the CPU has SSE4.1 (checked above).
        let out = unsafe { tanh_lanes_sse41(*quad) };
        out.is_some_and(|out| {
            out.iter()
                .zip(quad)
                .all(|(o, x)| o.to_bits() == x.tanh().to_bits())
        })
    })
}

/// The four lanes of glibc's tanhf, where every lane is finite (else `None`).
///
/// # Safety
/// The CPU must have SSE4.1.
#[target_feature(enable = "sse4.1")]
pub unsafe fn tanh_lanes_sse41(xs: [f32; 4]) -> Option<[f32; 4]> {
    let mut out = [0.0f32; 4];
    _mm_storeu_ps(out.as_mut_ptr(), tanh_lanes(_mm_loadu_ps(xs.as_ptr()))?);
    Some(out)
}

/// `y + Σ_j o_j·tanh(w_j0·x_0 + w_j1·x_1 + b_j)` over four neurons in f32, the sum in neuron
/// order, each operation the scalar one's, so bit for bit [`NeuronQuad::add_one_by_one`] with the
/// C library's tanhf; `None` where the fast path is not in use here or a pre-activation is NaN or
/// ±∞ (the caller computes them one by one). The pre-activations and products stay in registers.
#[inline]
pub fn four_neurons(y: f32, x: [f32; 2], quad: NeuronQuad<'_, f32>) -> Option<f32> {
    if in_use() {
        // SAFETY: `in_use` is only true after the CPU was found to have SSE4.1.
        unsafe { four_neurons_sse41(y, x, quad) }
    } else {
        None
    }
}

/// [`four_neurons`]' pass.
///
/// # Safety
/// The CPU must have SSE4.1.
#[target_feature(enable = "sse4.1")]
unsafe fn four_neurons_sse41(y: f32, x: [f32; 2], quad: NeuronQuad<'_, f32>) -> Option<f32> {
    let [[w00, w01], [w10, w11], [w20, w21], [w30, w31]] = *quad.weights;
    let first = _mm_set_ps(w30, w20, w10, w00);
    let second = _mm_set_ps(w31, w21, w11, w01);
    // (w_j0·x_0 + w_j1·x_1) + b_j, as the scalar code's left-to-right sum.
    let pre = _mm_add_ps(
        _mm_add_ps(
            _mm_mul_ps(first, _mm_set1_ps(x[0])),
            _mm_mul_ps(second, _mm_set1_ps(x[1])),
        ),
        _mm_loadu_ps(quad.bias.as_ptr()),
    );
    let products = _mm_mul_ps(_mm_loadu_ps(quad.output.as_ptr()), tanh_lanes(pre)?);
    let p0 = _mm_cvtss_f32(products);
    let p1 = _mm_cvtss_f32(_mm_shuffle_ps::<0b01>(products, products));
    let p2 = _mm_cvtss_f32(_mm_movehl_ps(products, products));
    let p3 = _mm_cvtss_f32(_mm_shuffle_ps::<0b11>(products, products));
    Some(y + p0 + p1 + p2 + p3)
}

/// Whether the four-lane pass is in use here (checked once, at first use).
#[inline]
fn in_use() -> bool {
    FAST_PATH.in_use()
}

/// glibc's tanhf on four lanes, where every lane is finite (else `None`).
///
/// # Safety
/// The CPU must have SSE4.1.
#[inline]
#[target_feature(enable = "sse4.1")]
unsafe fn tanh_lanes(x: __m128) -> Option<__m128> {
    let sign = _mm_set1_ps(-0.0);
    let one = _mm_set1_ps(1.0);
    let two = _mm_set1_ps(2.0);
    let ax = _mm_andnot_ps(sign, x);
    if _mm_movemask_ps(_mm_cmplt_ps(ax, _mm_set1_ps(f32::INFINITY))) != 0xF {
        return None;
    }
    // t = expm1f(2|x|) for |x| ≥ 1, expm1f(−2|x|) below.
    let big = _mm_cmpge_ps(ax, one);
    let arg = _mm_blendv_ps(_mm_mul_ps(ax, _mm_set1_ps(-2.0)), _mm_add_ps(ax, ax), big);
    let t = expm1f_for_tanhf(arg, sign, one);
    // z = 1 − 2/(t + 2) for |x| ≥ 1, −t/(t + 2) below; then x's sign.
    let q = _mm_div_ps(
        _mm_blendv_ps(_mm_xor_ps(t, sign), two, big),
        _mm_add_ps(t, two),
    );
    let z = _mm_blendv_ps(q, _mm_sub_ps(one, q), big);
    let x_sign = _mm_and_ps(x, sign);
    // |x| ≥ 22: ±(1 − 10⁻³⁰), which is ±1; |x| < 2⁻⁵⁵: x·(1 + x) (x itself, ±0 included).
    let saturated = _mm_cmpge_ps(ax, _mm_set1_ps(22.0));
    let tiny = _mm_cmplt_ps(ax, _mm_set1_ps(TINY));
    let r = _mm_blendv_ps(_mm_xor_ps(z, x_sign), _mm_or_ps(one, x_sign), saturated);
    Some(_mm_blendv_ps(r, _mm_mul_ps(x, _mm_add_ps(one, x)), tiny))
}

/// glibc 2.36's expm1f for the arguments tanhf passes: in (−2, −2⁻⁵⁴] or [2, 44). There k
/// (x ≈ k ln2 + r) is 0, −1, −2 or −3 for the first and 3 to 63 for the second, so neither
/// k = 1's branch nor the overflow filter is reached; an argument below 2⁻²⁵ is returned as is.
#[inline]
#[target_feature(enable = "sse4.1")]
unsafe fn expm1f_for_tanhf(arg: __m128, sign: __m128, one: __m128) -> __m128 {
    // The bits of |arg|: k = 0 for |arg| ≤ ln2/2 (≤ 0x3eb17218), k = −1 for a negative
    // |arg| < 1.5 ln2 (< 0x3f851592; a positive arg is ≥ 2), else trunc(arg/ln2 ± 1/2).
    // hi = arg − k ln2_hi (the product exact), lo = k ln2_lo; with k = 0, hi = arg and lo = 0
    // exactly, as the scalar code's unreduced branch; with k = −1, hi = arg + ln2_hi and
    // lo = −ln2_lo, as its k = −1 branch.
    let bits = _mm_castps_si128(_mm_andnot_ps(sign, arg));
    let reduce = _mm_cmpgt_epi32(bits, _mm_set1_epi32(0x3eb1_7218));
    let near = _mm_cmplt_epi32(bits, _mm_set1_epi32(0x3f85_1592));
    let below_2_25 = _mm_castsi128_ps(_mm_cmplt_epi32(bits, _mm_set1_epi32(0x3300_0000)));
    let half = _mm_or_ps(_mm_and_ps(arg, sign), _mm_set1_ps(0.5));
    let k_far = _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(_mm_set1_ps(INVLN2), arg), half));
    let k_int = _mm_and_si128(_mm_blendv_epi8(k_far, _mm_set1_epi32(-1), near), reduce);
    let k = _mm_cvtepi32_ps(k_int);
    let hi = _mm_sub_ps(arg, _mm_mul_ps(k, _mm_set1_ps(LN2_HI)));
    let lo = _mm_mul_ps(k, _mm_set1_ps(LN2_LO));
    let x = _mm_sub_ps(hi, lo);
    let c = _mm_sub_ps(_mm_sub_ps(hi, x), lo);
    // The primary range: r1 = 1 + hxs (Q1 + hxs (Q2 + hxs (Q3 + hxs (Q4 + hxs Q5)))).
    let hfx = _mm_mul_ps(_mm_set1_ps(0.5), x);
    let hxs = _mm_mul_ps(x, hfx);
    let horner = |acc: __m128, q: f32| _mm_add_ps(_mm_mul_ps(acc, hxs), _mm_set1_ps(q));
    let inner = horner(horner(horner(_mm_set1_ps(Q5), Q4), Q3), Q2);
    let r1 = _mm_add_ps(_mm_mul_ps(horner(inner, Q1), hxs), one);
    let t = _mm_sub_ps(_mm_set1_ps(3.0), _mm_mul_ps(r1, hfx));
    let e = _mm_mul_ps(
        _mm_div_ps(
            _mm_sub_ps(r1, t),
            _mm_sub_ps(_mm_set1_ps(6.0), _mm_mul_ps(x, t)),
        ),
        hxs,
    );
    // k = 0: x − (x e − hxs).
    let k0 = _mm_sub_ps(x, _mm_sub_ps(_mm_mul_ps(x, e), hxs));
    // Otherwise e = x (e − c) − c − hxs, and:
    let e = _mm_sub_ps(_mm_sub_ps(_mm_mul_ps(x, _mm_sub_ps(e, c)), c), hxs);
    // k = −1: (x − e)/2 − 1/2.
    let k_minus_1 = _mm_sub_ps(
        _mm_mul_ps(_mm_sub_ps(x, e), _mm_set1_ps(0.5)),
        _mm_set1_ps(0.5),
    );
    // y·2^k by adding k to the exponent's bits.
    let k_exponent = _mm_slli_epi32::<23>(k_int);
    let scale = |y: __m128| _mm_castsi128_ps(_mm_add_epi32(_mm_castps_si128(y), k_exponent));
    let e_minus_x = _mm_sub_ps(e, x);
    // k ≤ −2 or k > 56: (1 − (e − x))·2^k − 1.
    let far = _mm_sub_ps(scale(_mm_sub_ps(one, e_minus_x)), one);
    // 2^−k, and 1 − 2^−k (exact for these k: the scalar code's bit pattern).
    let two_to_minus_k = _mm_castsi128_ps(_mm_slli_epi32::<23>(_mm_sub_epi32(
        _mm_set1_epi32(0x7f),
        k_int,
    )));
    // 2 ≤ k < 23: ((1 − 2^−k) − (e − x))·2^k.
    let below_23 = scale(_mm_sub_ps(_mm_sub_ps(one, two_to_minus_k), e_minus_x));
    // 23 ≤ k ≤ 56: ((x − (e + 2^−k)) + 1)·2^k.
    let from_23 = scale(_mm_add_ps(
        _mm_sub_ps(x, _mm_add_ps(e, two_to_minus_k)),
        one,
    ));
    let between = |lo: i32, hi: i32| {
        _mm_castsi128_ps(_mm_andnot_si128(
            _mm_or_si128(
                _mm_cmplt_epi32(k_int, _mm_set1_epi32(lo)),
                _mm_cmpgt_epi32(k_int, _mm_set1_epi32(hi)),
            ),
            _mm_set1_epi32(-1),
        ))
    };
    let mut y = far;
    y = _mm_blendv_ps(y, from_23, between(23, 56));
    y = _mm_blendv_ps(y, below_23, between(2, 22));
    y = _mm_blendv_ps(y, k_minus_1, between(-1, -1));
    y = _mm_blendv_ps(y, k0, between(0, 0));
    _mm_blendv_ps(y, arg, below_2_25)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Four lanes against `f32::tanh`: the number of lanes that differ, or `None` where the fast
    /// path is not in use or a lane is NaN or ±∞.
    fn compare(quad: [f32; 4]) -> Option<usize> {
        if !is_x86_feature_detected!("sse4.1") {
            return None;
        }
        // SAFETY: the CPU has SSE4.1 (checked above).
        let out = unsafe { tanh_lanes_sse41(quad) }?;
        Some(
            out.iter()
                .zip(&quad)
                .filter(|(o, x)| o.to_bits() != x.tanh().to_bits())
                .count(),
        )
    }

    /// The four lanes equal the C library's tanhf bit for bit on every float whose tanhf is
    /// computed, all 994 million magnitudes of 2⁻⁵⁵ ≤ |x| < 22 with both signs (about 17 s), and on
    /// every 64th bit pattern of the one-line branches around them (below 2⁻⁵⁵ and from 22 to the
    /// largest float). Where the machine does not use the fast path (no SSE4.1, another C library)
    /// there is nothing to compare, and the test says so; with glibc 2.36 (this project's machines,
    /// the version it was written from) it must be in use.
    #[test]
    fn four_lanes_are_the_c_librarys_tanhf_on_every_float() {
        if !check_against_the_library() {
            assert!(
                !(is_x86_feature_detected!("sse4.1")
                    && crate::checked_once::glibc_version().as_deref() == Some("2.36")),
                "glibc 2.36 with SSE4.1, but the four lanes are not its tanhf"
            );
            eprintln!("the four-lane tanhf is not in use on this machine; nothing to compare");
            return;
        }
        // Two bit patterns a quad, each with both signs; every range's ends are even.
        let (lo, hi) = (TINY.to_bits(), 22f32.to_bits());
        let (mut lanes, mut wrong) = (0usize, 0usize);
        let mut sweep = |from: u32, to: u32, step: u32| {
            for b in (from..to).step_by(2 * step as usize) {
                let (x, y) = (f32::from_bits(b), f32::from_bits(b + step));
                if let Some(w) = compare([x, -x, y, -y]) {
                    wrong += w;
                    lanes += 4;
                }
            }
        };
        sweep(lo, hi, 1);
        sweep(0, lo, 64);
        sweep(hi, f32::INFINITY.to_bits(), 64);
        let outside = (lo + f32::INFINITY.to_bits() - hi) / 64;
        assert_eq!(
            lanes,
            2 * (hi - lo + outside) as usize,
            "every float, both signs"
        );
        assert_eq!(wrong, 0, "{wrong} of {lanes} lanes differ from f32::tanh");
    }

    /// The f32 four neurons' pass equals the one-neuron loop bit for bit on 200,000 random
    /// networks and inputs (weights in ±8, inputs in ±3: pre-activations past tanhf's saturation
    /// at 22).
    #[test]
    fn four_neurons_are_the_one_neuron_loop_bit_for_bit() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut r = |scale: f32| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            ((state >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 2.0 * scale
        };
        let (mut fast, mut declined) = (0usize, 0usize);
        for _ in 0..200_000 {
            let w = [0; 4].map(|_| [r(8.0), r(8.0)]);
            let (b, o) = ([0; 4].map(|_| r(8.0)), [0; 4].map(|_| r(2.0)));
            let (x, y) = ([r(3.0), r(3.0)], r(1.0));
            let quad = NeuronQuad {
                weights: &w,
                bias: &b,
                output: &o,
            };
            // The one-neuron loop, written out here rather than taken from the crate.
            let mut want = y;
            for ((wj, bj), oj) in w.iter().zip(&b).zip(&o) {
                want += *oj * (wj[0] * x[0] + wj[1] * x[1] + *bj).tanh();
            }
            match four_neurons(y, x, quad) {
                Some(got) => {
                    assert_eq!(got.to_bits(), want.to_bits(), "{w:?} {b:?} {o:?} {x:?} {y}");
                    fast += 1;
                }
                None => declined += 1,
            }
            assert_eq!(
                <f32 as crate::Real>::four_neurons(y, x, quad).to_bits(),
                want.to_bits()
            );
        }
        if check_against_the_library() {
            assert_eq!((fast, declined), (200_000, 0), "every finite quad is taken");
        }
    }

    /// A NaN or ±∞ lane leaves the quad to the scalar code (every finite one is compared above).
    #[test]
    fn only_a_nan_or_infinite_lane_declines_the_quad() {
        if !is_x86_feature_detected!("sse4.1") {
            return;
        }
        for odd in [f32::INFINITY, f32::NEG_INFINITY, f32::NAN] {
            // SAFETY: the CPU has SSE4.1 (checked above).
            let out = unsafe { tanh_lanes_sse41([0.5, -0.25, odd, 3.0]) };
            assert!(out.is_none(), "{odd}");
        }
    }
}
