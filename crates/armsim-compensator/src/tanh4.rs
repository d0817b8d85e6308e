//! Four tanh at once, each lane the C library's tanh to the bit: the hidden layer's four neurons
//! in one AVX2 pass instead of four calls ([`four_neurons`]: the pre-activations, the tanh and the
//! output products in registers, the sum in neuron order).
//!
//! What it computes is glibc's `tanh` (fdlibm's algorithm, `1 − 2/(t + 2)` for |x| ≥ 1 and
//! `−t/(t + 2)` below, with `t = expm1(±2|x|)`), with `expm1` as glibc 2.36 builds it for a CPU
//! with FMA (`__expm1_fma`, which its `expm1` selects there): the same operations in the same
//! order, each fused multiply-add where that build fuses. The lanes take every branch of the
//! scalar code at once and keep the one their argument takes; the four results are the scalar
//! ones because each IEEE operation on a lane is the scalar operation.
//!
//! It is used only where it has been shown to be the library's tanh: the CPU has AVX2 and FMA, and
//! a check at first use ([`check_against_the_library`]) finds the four-lane results equal to
//! `f64::tanh` on 16,384 arguments across every branch. Elsewhere (another C library, another
//! version, a CPU without FMA, a build without `std`) the caller computes tanh one by one, as
//! before: the results are the same on every path, only the time differs. Every finite lane is
//! covered (tanh's own branches for |x| ≥ 22, ±1, and below 2⁻⁵⁵, `x·(1 + x)`); a quad with a NaN
//! or ±∞ goes the scalar way.

#![allow(unsafe_code)] // AVX2 intrinsics, behind the runtime check that the CPU has them

use crate::checked_once::CheckedOnce;
use crate::network::NeuronQuad;
use std::arch::x86_64::*;

// fdlibm's constants (s_expm1.c), as their bit patterns.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
const INVLN2: f64 = f64::from_bits(0x3ff7_1547_652b_82fe);
const Q1: f64 = f64::from_bits(0xbfa1_1111_1111_10f4);
const Q2: f64 = f64::from_bits(0x3f5a_01a0_19fe_5585);
const Q3: f64 = f64::from_bits(0xbf14_ce19_9eaa_dbb7);
const Q4: f64 = f64::from_bits(0x3ed0_cfca_86e6_5239);
const Q5: f64 = f64::from_bits(0xbe8a_fdb7_6e09_c32d);

/// 2⁻⁵⁵: below it tanh returns `x·(1 + x)` (a branch the lanes take too).
const TINY: f64 = f64::from_bits(0x3c80_0000_0000_0000);

static FAST_PATH: CheckedOnce = CheckedOnce::new(check_against_the_library);

/// Whether this CPU has AVX2 and FMA and the four-lane tanh equals `f64::tanh` on 16,384
/// arguments: magnitudes from 2⁻⁵⁵ to 22 in a geometric sweep, both signs, with every branch of
/// expm1 (k = 0, −1, −2, −3, 3 to 19, 20 to 56, 57 to 63) and the ends of each, and on the
/// branches around it (±0, a subnormal, 2⁻⁵⁶, 22, 10³⁰⁰, the largest double).
pub fn check_against_the_library() -> bool {
    if !(is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")) {
        return false;
    }
    let (lo, hi) = (TINY, 22.0f64);
    let n = 16_384;
    let ratio = (hi / lo).ln() / f64::from(n - 1);
    let mut quad = [0.0; 4];
    for i in 0..n {
        let x = (lo * (ratio * f64::from(i)).exp()).min(f64::from_bits(22f64.to_bits() - 1));
        let lane = (i % 4) as usize;
        if let Some(q) = quad.get_mut(lane) {
            *q = if i % 3 == 0 { -x } else { x };
        }
        if lane == 3 {
            let mut out = quad;
            // SAFETY: the CPU has AVX2 and FMA (checked above).
            if !unsafe { tanh4_avx2_fma(&mut out) } {
                return false;
            }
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
        [0.0, -0.0, 5e-324, -TINY / 2.0],
        [22.0, -22.0, 1e300, -f64::MAX],
    ];
    edges.iter().all(|quad| {
        let mut out = *quad;
        // SAFETY: the CPU has AVX2 and FMA (checked above).
        let taken = unsafe { tanh4_avx2_fma(&mut out) };
        taken
            && out
                .iter()
                .zip(quad)
                .all(|(o, x)| o.to_bits() == x.tanh().to_bits())
    })
}

/// The four lanes of glibc's tanh, where every lane is finite (else false, untouched).
///
/// # Safety
/// The CPU must have AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
pub unsafe fn tanh4_avx2_fma(xs: &mut [f64; 4]) -> bool {
    match tanh_lanes(_mm256_loadu_pd(xs.as_ptr())) {
        Some(r) => {
            _mm256_storeu_pd(xs.as_mut_ptr(), r);
            true
        }
        None => false,
    }
}

/// `y + Σ_j o_j·tanh(w_j0·x_0 + w_j1·x_1 + b_j)` over four neurons, the sum in neuron order, each
/// operation the scalar one's (Rust fuses no multiply-add), so bit for bit
/// [`NeuronQuad::add_one_by_one`] with the C library's tanh; `None` where the fast path is not in
/// use here or a pre-activation is NaN or ±∞ (the caller computes them one by one).
///
/// The pre-activations and the products stay in registers: writing four numbers to memory and
/// reading them back as one vector stalls the load (store-to-load forwarding does not merge
/// stores), which took 13.6% of the four-lane pass's profile samples (docs/measurements.md).
#[inline]
pub fn four_neurons(y: f64, x: [f64; 2], quad: NeuronQuad<'_, f64>) -> Option<f64> {
    if in_use() {
        // SAFETY: `in_use` is only true after the CPU was found to have AVX2 and FMA.
        unsafe { four_neurons_avx2_fma(y, x, quad) }
    } else {
        None
    }
}

/// [`four_neurons`]' pass.
///
/// # Safety
/// The CPU must have AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
unsafe fn four_neurons_avx2_fma(y: f64, x: [f64; 2], quad: NeuronQuad<'_, f64>) -> Option<f64> {
    let pre = pre_activations(quad.weights, quad.bias, x);
    let products = _mm256_mul_pd(_mm256_loadu_pd(quad.output.as_ptr()), tanh_lanes(pre)?);
    let low = _mm256_castpd256_pd128(products);
    let high = _mm256_extractf128_pd::<1>(products);
    let p0 = _mm_cvtsd_f64(low);
    let p1 = _mm_cvtsd_f64(_mm_unpackhi_pd(low, low));
    let p2 = _mm_cvtsd_f64(high);
    let p3 = _mm_cvtsd_f64(_mm_unpackhi_pd(high, high));
    Some(y + p0 + p1 + p2 + p3)
}

/// The four neurons' activations `tanh(w_j0·x_0 + w_j1·x_1 + b_j)`, each bit for bit the scalar
/// expression with the C library's tanh (the trainer's forward pass); `None` where the fast path
/// is not in use here or a pre-activation is NaN or ±∞ (the caller computes them one by one).
#[inline]
pub fn hidden_activations(
    weights: &[[f64; 2]; 4],
    bias: &[f64; 4],
    x: [f64; 2],
) -> Option<[f64; 4]> {
    if !in_use() {
        return None;
    }
    let mut out = [0.0; 4];
    // SAFETY: `in_use` is only true after the CPU was found to have AVX2 and FMA.
    let taken = unsafe { hidden_activations_avx2_fma(weights, bias, x, &mut out) };
    taken.then_some(out)
}

/// [`hidden_activations`]' pass, into `out` (false, `out` untouched, where a lane is not finite).
///
/// # Safety
/// The CPU must have AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
unsafe fn hidden_activations_avx2_fma(
    weights: &[[f64; 2]; 4],
    bias: &[f64; 4],
    x: [f64; 2],
    out: &mut [f64; 4],
) -> bool {
    match tanh_lanes(pre_activations(weights, bias, x)) {
        Some(h) => {
            _mm256_storeu_pd(out.as_mut_ptr(), h);
            true
        }
        None => false,
    }
}

/// `(w_j0·x_0 + w_j1·x_1) + b_j` on four lanes, the scalar code's left-to-right sum.
///
/// # Safety
/// The CPU must have AVX2 and FMA.
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn pre_activations(weights: &[[f64; 2]; 4], bias: &[f64; 4], x: [f64; 2]) -> __m256d {
    let [[w00, w01], [w10, w11], [w20, w21], [w30, w31]] = *weights;
    let first = _mm256_set_pd(w30, w20, w10, w00);
    let second = _mm256_set_pd(w31, w21, w11, w01);
    _mm256_add_pd(
        _mm256_add_pd(
            _mm256_mul_pd(first, _mm256_set1_pd(x[0])),
            _mm256_mul_pd(second, _mm256_set1_pd(x[1])),
        ),
        _mm256_loadu_pd(bias.as_ptr()),
    )
}

/// Whether the four-lane pass is in use here (checked once, at first use).
#[inline]
fn in_use() -> bool {
    FAST_PATH.in_use()
}

/// glibc's tanh on four lanes, where every lane is finite (else `None`).
///
/// # Safety
/// The CPU must have AVX2 and FMA.
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn tanh_lanes(x: __m256d) -> Option<__m256d> {
    let sign = _mm256_set1_pd(-0.0);
    let one = _mm256_set1_pd(1.0);
    let two = _mm256_set1_pd(2.0);
    let ax = _mm256_andnot_pd(sign, x);
    let finite = _mm256_cmp_pd::<_CMP_LT_OQ>(ax, _mm256_set1_pd(f64::INFINITY));
    if _mm256_movemask_pd(finite) != 0xF {
        return None;
    }
    // tanh: t = expm1(2|x|) for |x| ≥ 1, expm1(−2|x|) below.
    let big = _mm256_cmp_pd::<_CMP_GE_OQ>(ax, one);
    let arg = _mm256_blendv_pd(
        _mm256_mul_pd(ax, _mm256_set1_pd(-2.0)),
        _mm256_add_pd(ax, ax),
        big,
    );
    let t = expm1_for_tanh(arg, sign, one);
    // z = 1 − 2/(t + 2) for |x| ≥ 1, −t/(t + 2) below; then x's sign.
    let q = _mm256_div_pd(
        _mm256_blendv_pd(_mm256_xor_pd(t, sign), two, big),
        _mm256_add_pd(t, two),
    );
    let z = _mm256_blendv_pd(q, _mm256_sub_pd(one, q), big);
    let x_sign = _mm256_and_pd(x, sign);
    // |x| ≥ 22: ±(1 − 10⁻³⁰⁰), which is ±1; |x| < 2⁻⁵⁵: x·(1 + x) (x itself, ±0 included).
    let saturated = _mm256_cmp_pd::<_CMP_GE_OQ>(ax, _mm256_set1_pd(22.0));
    let tiny = _mm256_cmp_pd::<_CMP_LT_OQ>(ax, _mm256_set1_pd(TINY));
    let r = _mm256_blendv_pd(
        _mm256_xor_pd(z, x_sign),
        _mm256_or_pd(one, x_sign),
        saturated,
    );
    Some(_mm256_blendv_pd(
        r,
        _mm256_mul_pd(x, _mm256_add_pd(one, x)),
        tiny,
    ))
}

/// fdlibm's expm1 as glibc 2.36 compiles it with FMA, for the arguments tanh passes: in
/// (−2, −2⁻⁵⁴] or [2, 44). There k (x ≈ k ln2 + r) is 0, −1, −2 or −3 for the first and 3 to 63
/// for the second, so neither k = 1's branch nor the overflow and tiny-argument filters are
/// reached.
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn expm1_for_tanh(arg: __m256d, sign: __m256d, one: __m256d) -> __m256d {
    // Argument reduction: k = 0 for |arg| ≤ ln2/2 (high word ≤ 0x3fd62e42), k = −1 for a
    // negative |arg| < 1.5 ln2 (high word < 0x3ff0a2b2; a positive arg is ≥ 2), else
    // trunc(arg/ln2 ± 1/2). hi = arg − k ln2_hi (fused), lo = k ln2_lo; with k = 0, hi = arg
    // and lo = 0 exactly, as the scalar code's unreduced branch.
    let high = _mm256_srli_epi64::<32>(_mm256_castpd_si256(_mm256_andnot_pd(sign, arg)));
    let reduce = _mm256_castsi256_pd(_mm256_cmpgt_epi64(high, _mm256_set1_epi64x(0x3fd6_2e42)));
    let near = _mm256_castsi256_pd(_mm256_cmpgt_epi64(_mm256_set1_epi64x(0x3ff0_a2b2), high));
    let half = _mm256_or_pd(_mm256_and_pd(arg, sign), _mm256_set1_pd(0.5));
    let k_far = _mm256_round_pd::<{ _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC }>(_mm256_add_pd(
        _mm256_mul_pd(_mm256_set1_pd(INVLN2), arg),
        half,
    ));
    let k = _mm256_and_pd(_mm256_blendv_pd(k_far, _mm256_set1_pd(-1.0), near), reduce);
    let hi = _mm256_fnmadd_pd(k, _mm256_set1_pd(LN2_HI), arg);
    let lo = _mm256_mul_pd(k, _mm256_set1_pd(LN2_LO));
    let x = _mm256_sub_pd(hi, lo);
    let c = _mm256_sub_pd(_mm256_sub_pd(hi, x), lo);
    // The primary range: r1 = R1 + h2 R2 + h4 R3 (fused as glibc's build fuses it).
    let hfx = _mm256_mul_pd(_mm256_set1_pd(0.5), x);
    let hxs = _mm256_mul_pd(x, hfx);
    let r1 = _mm256_fmadd_pd(hxs, _mm256_set1_pd(Q1), one);
    let h2 = _mm256_mul_pd(hxs, hxs);
    let r2 = _mm256_fmadd_pd(hxs, _mm256_set1_pd(Q3), _mm256_set1_pd(Q2));
    let h4 = _mm256_mul_pd(h2, h2);
    let r3 = _mm256_fmadd_pd(hxs, _mm256_set1_pd(Q5), _mm256_set1_pd(Q4));
    let r1 = _mm256_fmadd_pd(h4, r3, _mm256_fmadd_pd(h2, r2, r1));
    let t = _mm256_fnmadd_pd(r1, hfx, _mm256_set1_pd(3.0));
    let e = _mm256_mul_pd(
        _mm256_div_pd(
            _mm256_sub_pd(r1, t),
            _mm256_fnmadd_pd(x, t, _mm256_set1_pd(6.0)),
        ),
        hxs,
    );
    // k = 0: x − (x e − hxs).
    let k0 = _mm256_sub_pd(x, _mm256_fmsub_pd(e, x, hxs));
    // Otherwise e = x (e − c) − c − hxs, and:
    let e = _mm256_sub_pd(_mm256_fmsub_pd(_mm256_sub_pd(e, c), x, c), hxs);
    // k = −1: (x − e)/2 − 1/2.
    let k_minus_1 = _mm256_fmadd_pd(
        _mm256_set1_pd(0.5),
        _mm256_sub_pd(x, e),
        _mm256_set1_pd(-0.5),
    );
    // y·2^k by adding k to the exponent (k as an integer from its double: |k| < 2⁵¹).
    let magic = _mm256_set1_pd(6_755_399_441_055_744.0);
    let k_int = _mm256_sub_epi64(
        _mm256_castpd_si256(_mm256_add_pd(k, magic)),
        _mm256_castpd_si256(magic),
    );
    let k_exponent = _mm256_slli_epi64::<52>(k_int);
    let scale =
        |y: __m256d| _mm256_castsi256_pd(_mm256_add_epi64(_mm256_castpd_si256(y), k_exponent));
    let e_minus_x = _mm256_sub_pd(e, x);
    // k ≤ −2 or k > 56: (1 − (e − x))·2^k − 1.
    let far = _mm256_sub_pd(scale(_mm256_sub_pd(one, e_minus_x)), one);
    // 2^−k, and 1 − 2^−k (exact for these k).
    let two_to_minus_k = _mm256_castsi256_pd(_mm256_slli_epi64::<52>(_mm256_sub_epi64(
        _mm256_set1_epi64x(0x3ff),
        k_int,
    )));
    // 2 ≤ k < 20: ((1 − 2^−k) − (e − x))·2^k.
    let below_20 = scale(_mm256_sub_pd(_mm256_sub_pd(one, two_to_minus_k), e_minus_x));
    // 20 ≤ k ≤ 56: ((x − (e + 2^−k)) + 1)·2^k.
    let from_20 = scale(_mm256_add_pd(
        _mm256_sub_pd(x, _mm256_add_pd(e, two_to_minus_k)),
        one,
    ));
    let between = |lo: f64, hi: f64| {
        _mm256_and_pd(
            _mm256_cmp_pd::<_CMP_GE_OQ>(k, _mm256_set1_pd(lo)),
            _mm256_cmp_pd::<_CMP_LE_OQ>(k, _mm256_set1_pd(hi)),
        )
    };
    let mut y = far;
    y = _mm256_blendv_pd(y, from_20, between(20.0, 56.0));
    y = _mm256_blendv_pd(y, below_20, between(2.0, 19.0));
    y = _mm256_blendv_pd(y, k_minus_1, between(-1.0, -1.0));
    _mm256_blendv_pd(y, k0, between(0.0, 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `xs[i] = tanh(xs[i])` for the four lanes, bit for bit the C library's; false (and `xs`
    /// untouched) where the fast path is not in use here or a lane is NaN or ±∞.
    fn tanh4(xs: &mut [f64; 4]) -> bool {
        // SAFETY: `in_use` is only true after the CPU was found to have AVX2 and FMA.
        in_use() && unsafe { tanh4_avx2_fma(xs) }
    }

    struct XorShift(u64);
    impl XorShift {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        fn unit(&mut self) -> f64 {
            (self.next() >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Four lanes against `f64::tanh`, or nothing where the fast path is not in use.
    fn compare(quad: [f64; 4]) -> usize {
        let mut out = quad;
        if !tanh4(&mut out) {
            return 0;
        }
        out.iter()
            .zip(&quad)
            .filter(|(o, x)| o.to_bits() != x.tanh().to_bits())
            .count()
    }

    /// The four lanes equal the C library's tanh bit for bit, on 4 million arguments: random
    /// magnitudes 2⁻⁵⁶ to 2⁵ on a log scale and uniform ones in (−25, 25), both signs, and every
    /// 2³⁸th bit pattern between 2⁻⁵⁶ and 24. Where the machine does not use the fast path
    /// (no AVX2/FMA, another C library) there is nothing to compare, and the test says so; with
    /// glibc 2.36 on a CPU with FMA (this project's machines) it must be in use.
    #[test]
    fn four_lanes_are_the_c_librarys_tanh_bit_for_bit() {
        if !check_against_the_library() {
            // The library this was written from must pass the check: a wrong constant or a
            // fused multiply-add too many lands here, not in a silent fallback.
            assert!(
                !(is_x86_feature_detected!("avx2")
                    && is_x86_feature_detected!("fma")
                    && crate::checked_once::glibc_version().as_deref() == Some("2.36")),
                "glibc 2.36 with FMA, but the four lanes are not its tanh"
            );
            eprintln!("the four-lane tanh is not in use on this machine; nothing to compare");
            return;
        }
        let mut rng = XorShift(0x9e37_79b9_7f4a_7c15);
        let mut quad = [0.0; 4];
        let mut lanes = 0usize;
        let mut wrong = 0usize;
        let mut push = |x: f64, quad: &mut [f64; 4]| {
            if let Some(q) = quad.get_mut(lanes % 4) {
                *q = x;
            }
            lanes += 1;
            if lanes & 3 == 0 {
                wrong += compare(*quad);
            }
        };
        for _ in 0..1_000_000 {
            let s = if rng.next() & 1 == 0 { 1.0 } else { -1.0 };
            let x = s * rng.unit() * (rng.unit() * 61.0 - 56.0).exp2();
            push(x, &mut quad);
        }
        for _ in 0..1_000_000 {
            push((rng.unit() - 0.5) * 50.0, &mut quad);
        }
        let (lo, hi) = ((-56f64).exp2().to_bits(), 24f64.to_bits());
        let mut b = lo;
        while b < hi {
            push(f64::from_bits(b), &mut quad);
            push(-f64::from_bits(b), &mut quad);
            b += 1 << 38;
        }
        assert!(lanes > 3_900_000, "{lanes} lanes");
        assert_eq!(wrong, 0, "{wrong} of {lanes} lanes differ from f64::tanh");
    }

    /// The four neurons' pass (pre-activations, tanh, the output sum in neuron order) equals the
    /// one-neuron loop bit for bit, on 200,000 random networks and inputs (weights in ±8, inputs
    /// in ±3: pre-activations up to about 50, past tanh's saturation at 22), and the forward pass
    /// of 1 to 9 neurons (a quad and a rest) equals the formula.
    #[test]
    fn four_neurons_are_the_one_neuron_loop_bit_for_bit() {
        let mut rng = XorShift(0x2545_f491_4f6c_dd1d);
        let mut r = |scale: f64| (rng.unit() - 0.5) * 2.0 * scale;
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
            assert_eq!(quad.add_one_by_one(y, x).to_bits(), want.to_bits());
            if let Some(h) = hidden_activations(&w, &b, x) {
                for ((hj, wj), bj) in h.iter().zip(&w).zip(&b) {
                    let scalar = (wj[0] * x[0] + wj[1] * x[1] + *bj).tanh();
                    assert_eq!(hj.to_bits(), scalar.to_bits());
                }
            }
            match four_neurons(y, x, quad) {
                Some(got) => {
                    assert_eq!(got.to_bits(), want.to_bits(), "{w:?} {b:?} {o:?} {x:?} {y}");
                    fast += 1;
                }
                None => declined += 1,
            }
            assert_eq!(
                <f64 as crate::Real>::four_neurons(y, x, quad).to_bits(),
                want.to_bits()
            );
        }
        if check_against_the_library() {
            assert_eq!((fast, declined), (200_000, 0), "every finite quad is taken");
        }
        let scaling = crate::NetScaling {
            torque: 0.44,
            velocity: 1.74,
            friction: 0.44,
            velocity_knee: None,
            torque_gate: None,
        };
        for hidden in 1..=9 {
            let w: Vec<[f64; 2]> = (0..hidden).map(|_| [r(3.0), r(3.0)]).collect();
            let b: Vec<f64> = (0..hidden).map(|_| r(2.0)).collect();
            let o: Vec<f64> = (0..hidden).map(|_| r(1.0)).collect();
            for _ in 0..1_000 {
                let (torque, velocity) = (r(1.0), r(3.0));
                let x = [torque / 0.44, velocity / 1.74];
                let mut y = -0.008;
                for ((wj, bj), oj) in w.iter().zip(&b).zip(&o) {
                    y += *oj * (wj[0] * x[0] + wj[1] * x[1] + *bj).tanh();
                }
                let got = crate::predict(&w, &b, &o, -0.008, &scaling, torque, velocity);
                assert_eq!(got.to_bits(), (y * 0.44).to_bits(), "{hidden} neurons");
            }
        }
    }

    /// A NaN or ±∞ lane leaves the quad to the scalar code; tanh's other branches (±0, below
    /// 2⁻⁵⁵, subnormal, 22 and past it) are the lanes' own, each the C library's value.
    #[test]
    fn only_a_nan_or_infinite_lane_declines_the_quad() {
        for odd in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            let mut q = [0.5, -0.25, odd, 3.0];
            let before = q.map(f64::to_bits);
            assert!(!tanh4(&mut q), "{odd}");
            assert_eq!(q.map(f64::to_bits), before);
        }
        if !check_against_the_library() {
            return;
        }
        let edge = [
            0.0,
            -0.0,
            5e-324,
            -1e-310,
            1e-300,
            -2.7e-17,
            22.0,
            -22.0,
            22.000000000000004,
            -30.0,
            1e300,
            f64::MAX,
        ];
        for quad in edge.chunks_exact(4) {
            let x: [f64; 4] = quad.try_into().unwrap_or_default();
            let mut out = x;
            assert!(tanh4(&mut out), "{x:?}");
            for (o, x) in out.iter().zip(&x) {
                assert_eq!(o.to_bits(), x.tanh().to_bits(), "tanh({x:e})");
            }
        }
    }
}
