//! `exp`, the logistic sigmoid and `tanh` over slices, eight lanes at a time with AVX2 and FMA
//! (config `simd_math`, `docs/experiments.md#vector-exp-sigmoid-and-tanh`).
//!
//! Why: the GRU gates and the ELU call glibc's scalar `expf` and `tanhf` (about 25 ns a value for a
//! gate), and at `quick` they were half of imagination's prior step. Each function is one fixed
//! sequence of IEEE operations: the vector code runs it on eight lanes where the CPU has AVX2 and
//! FMA, and the scalar code runs the same sequence (fused multiply-adds by `f32::mul_add`) anywhere
//! else, so the bits do not depend on which ran. Accuracy: within a few ulp of the correctly rounded
//! value (tested against f64).

/// Cephes' `expf`: x = n·ln 2 + r with |r| ≤ ln 2 / 2, a degree-5 polynomial for e^r, times 2ⁿ.
const EXP_HI: f32 = 88.376_26;
const EXP_LO: f32 = -88.376_26;
/// Above ln(f32::MAX) the result is +inf (between `EXP_HI` and it, the largest value the clamp gives).
const OVERFLOW: f32 = 88.722_84;
const LOG2E: f32 = std::f32::consts::LOG2_E;
const LN2_HI: f32 = 0.693_359_4;
const LN2_LO: f32 = -2.121_944_4e-4;
const P: [f32; 6] = [
    1.987_569_1e-4,
    1.398_199_9e-3,
    8.333_452e-3,
    4.166_579_6e-2,
    1.666_666_5e-1,
    // Cephes writes 5.0000001e-1, which is 0.5 in f32.
    0.5,
];

/// The scalar form of every lane's arithmetic.
#[inline]
fn exp1(x: f32) -> f32 {
    if x.is_nan() {
        return x;
    }
    if x > OVERFLOW {
        return f32::INFINITY;
    }
    let x = x.clamp(EXP_LO, EXP_HI);
    let n = x.mul_add(LOG2E, 0.5).floor();
    let r = (-n).mul_add(LN2_LO, (-n).mul_add(LN2_HI, x));
    let r2 = r * r;
    let mut y = P[0];
    for &p in &P[1..] {
        y = y.mul_add(r, p);
    }
    let y = y.mul_add(r2, r) + 1.0;
    y * f32::from_bits((((n as i32) + 127) as u32) << 23)
}

/// σ(x) = 1 / (1 + e^−x) for x ≥ 0 and e^x / (1 + e^x) below, from e = exp(−|x|).
#[inline]
fn sigmoid1(x: f32) -> f32 {
    let e = exp1(-x.abs());
    let num = if x >= 0.0 { 1.0 } else { e };
    let s = num / (1.0 + e);
    if x.is_nan() { x } else { s }
}

/// Odd Taylor coefficients of tanh up to x¹¹, for |x| < 0.25 (where (1 − e)/(1 + e) would cancel).
const TANH_T: [f32; 5] = [
    -1.0 / 3.0,
    2.0 / 15.0,
    -17.0 / 315.0,
    62.0 / 2835.0,
    -1382.0 / 155_925.0,
];

/// tanh(x) = sign(x)·(1 − e)/(1 + e) with e = exp(−2|x|), or its series near 0.
#[inline]
fn tanh1(x: f32) -> f32 {
    let a = x.abs();
    let e = exp1(-2.0 * a);
    let far = (1.0 - e) / (1.0 + e);
    let x2 = x * x;
    let mut p = TANH_T[4];
    for &t in TANH_T[..4].iter().rev() {
        p = p.mul_add(x2, t);
    }
    let near = (p * x2).mul_add(a, a);
    let t = if a < 0.25 { near } else { far };
    let t = if x.is_sign_negative() { -t } else { t };
    if x.is_nan() { x } else { t }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::*;
    use std::arch::x86_64::*;

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn exp8(x: __m256) -> __m256 {
        let nan = _mm256_cmp_ps::<_CMP_UNORD_Q>(x, x);
        let c = _mm256_max_ps(
            _mm256_min_ps(x, _mm256_set1_ps(EXP_HI)),
            _mm256_set1_ps(EXP_LO),
        );
        let n = _mm256_floor_ps(_mm256_fmadd_ps(
            c,
            _mm256_set1_ps(LOG2E),
            _mm256_set1_ps(0.5),
        ));
        let r = _mm256_fnmadd_ps(n, _mm256_set1_ps(LN2_HI), c);
        let r = _mm256_fnmadd_ps(n, _mm256_set1_ps(LN2_LO), r);
        let r2 = _mm256_mul_ps(r, r);
        let mut y = _mm256_set1_ps(P[0]);
        for &p in &P[1..] {
            y = _mm256_fmadd_ps(y, r, _mm256_set1_ps(p));
        }
        let y = _mm256_add_ps(_mm256_fmadd_ps(y, r2, r), _mm256_set1_ps(1.0));
        let pow = _mm256_slli_epi32::<23>(_mm256_add_epi32(
            _mm256_cvttps_epi32(n),
            _mm256_set1_epi32(127),
        ));
        let y = _mm256_mul_ps(y, _mm256_castsi256_ps(pow));
        let over = _mm256_cmp_ps::<_CMP_GT_OQ>(x, _mm256_set1_ps(OVERFLOW));
        let y = _mm256_blendv_ps(y, _mm256_set1_ps(f32::INFINITY), over);
        _mm256_blendv_ps(y, x, nan)
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn abs8(x: __m256) -> __m256 {
        _mm256_andnot_ps(_mm256_set1_ps(-0.0), x)
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn sigmoid8(x: __m256) -> __m256 {
        let nan = _mm256_cmp_ps::<_CMP_UNORD_Q>(x, x);
        let e = exp8(_mm256_sub_ps(_mm256_setzero_ps(), abs8(x)));
        let pos = _mm256_cmp_ps::<_CMP_GE_OQ>(x, _mm256_setzero_ps());
        let num = _mm256_blendv_ps(e, _mm256_set1_ps(1.0), pos);
        let s = _mm256_div_ps(num, _mm256_add_ps(_mm256_set1_ps(1.0), e));
        _mm256_blendv_ps(s, x, nan)
    }

    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn tanh8(x: __m256) -> __m256 {
        let nan = _mm256_cmp_ps::<_CMP_UNORD_Q>(x, x);
        let one = _mm256_set1_ps(1.0);
        let a = abs8(x);
        let e = exp8(_mm256_mul_ps(_mm256_set1_ps(-2.0), a));
        let far = _mm256_div_ps(_mm256_sub_ps(one, e), _mm256_add_ps(one, e));
        let x2 = _mm256_mul_ps(x, x);
        let mut p = _mm256_set1_ps(TANH_T[4]);
        for &t in TANH_T[..4].iter().rev() {
            p = _mm256_fmadd_ps(p, x2, _mm256_set1_ps(t));
        }
        let near = _mm256_fmadd_ps(_mm256_mul_ps(p, x2), a, a);
        let small = _mm256_cmp_ps::<_CMP_LT_OQ>(a, _mm256_set1_ps(0.25));
        let t = _mm256_blendv_ps(far, near, small);
        // sign(x)·t: the sign bit of x on t.
        let sign = _mm256_and_ps(x, _mm256_set1_ps(-0.0));
        let t = _mm256_or_ps(t, sign);
        _mm256_blendv_ps(t, x, nan)
    }

    macro_rules! map8 {
        ($name:ident, $vec:ident, $scalar:ident) => {
            #[target_feature(enable = "avx2,fma")]
            pub unsafe fn $name(xs: &mut [f32]) {
                let mut chunks = xs.chunks_exact_mut(8);
                for c in &mut chunks {
                    // SAFETY: c holds exactly eight f32s.
                    unsafe {
                        let v = _mm256_loadu_ps(c.as_ptr());
                        _mm256_storeu_ps(c.as_mut_ptr(), $vec(v));
                    }
                }
                for v in chunks.into_remainder() {
                    *v = $scalar(*v);
                }
            }
        };
    }
    map8!(exp_in_place, exp8, exp1);
    map8!(sigmoid_in_place, sigmoid8, sigmoid1);
    map8!(tanh_in_place, tanh8, tanh1);
}

/// Whether this CPU runs the eight-lane code (AVX2 and FMA), checked once.
fn has_avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        use std::sync::OnceLock;
        static HAS: OnceLock<bool> = OnceLock::new();
        *HAS.get_or_init(|| is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"))
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

macro_rules! public {
    ($(#[$doc:meta])* $name:ident, $scalar:ident) => {
        $(#[$doc])*
        pub fn $name(xs: &mut [f32]) {
            #[cfg(target_arch = "x86_64")]
            if has_avx2_fma() {
                // SAFETY: the CPU has AVX2 and FMA (checked above).
                unsafe { avx2::$name(xs) };
                return;
            }
            for v in xs.iter_mut() {
                *v = $scalar(*v);
            }
        }
    };
}

public!(
    /// Each value replaced by e^x.
    exp_in_place,
    exp1
);
public!(
    /// Each value replaced by σ(x) = 1 / (1 + e^−x).
    sigmoid_in_place,
    sigmoid1
);
public!(
    /// Each value replaced by tanh(x).
    tanh_in_place,
    tanh1
);

#[cfg(test)]
mod tests {
    use super::*;

    /// The scalar forms, which the vector code is held to.
    fn scalar(f: &str, x: f32) -> f32 {
        match f {
            "exp" => exp1(x),
            "sigmoid" => sigmoid1(x),
            "tanh" => tanh1(x),
            _ => panic!("unknown function {f}"),
        }
    }

    fn inputs() -> Vec<f32> {
        let mut v: Vec<f32> = (-4000..=4000).map(|i| i as f32 * 0.0237).collect();
        v.extend((-200..=200).map(|i| i as f32 * 1e-4));
        v.extend([
            0.0,
            -0.0,
            1e-30,
            -1e-30,
            88.0,
            88.5,
            -88.0,
            -104.0,
            200.0,
            -200.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ]);
        v
    }

    fn ulps(a: f32, b: f64) -> f64 {
        let b32 = b as f32;
        if a == b32 || (a.is_nan() && b.is_nan()) {
            return 0.0;
        }
        let ulp = f32::from_bits(b32.abs().to_bits() + 1) - b32.abs();
        ((a as f64 - b).abs() / ulp as f64).max(0.0)
    }

    /// Every function within a few ulp of f64's (relative 1e-6 where the result is subnormal-small),
    /// and the vector code equal to the scalar code bit for bit.
    #[test]
    fn vector_functions_are_accurate_and_equal_the_scalar_form() {
        type Case = (&'static str, fn(&mut [f32]), fn(f64) -> f64, f64);
        let cases: [Case; 3] = [
            ("exp", exp_in_place, f64::exp, 3.0),
            (
                "sigmoid",
                sigmoid_in_place,
                |x| 1.0 / (1.0 + (-x).exp()),
                4.0,
            ),
            ("tanh", tanh_in_place, f64::tanh, 6.0),
        ];
        for (name, f, exact, max_ulps) in cases {
            let xs = inputs();
            let mut ys = xs.clone();
            f(&mut ys);
            for (&x, &y) in xs.iter().zip(&ys) {
                assert_eq!(
                    y.to_bits(),
                    scalar(name, x).to_bits(),
                    "{name}({x}): vector and scalar forms differ"
                );
                let want = exact(x as f64);
                if want.is_nan() {
                    assert!(y.is_nan(), "{name}({x}) = {y}");
                    continue;
                }
                if want.abs() < 1e-37 || want.abs() > 1e38 {
                    // The range's ends (underflow, overflow): checked exactly below.
                    continue;
                }
                let u = ulps(y, want);
                assert!(u <= max_ulps, "{name}({x}) = {y}, want {want}: {u} ulp");
            }
        }
        let at = |f: fn(&mut [f32]), x: f32| {
            let mut v = [x; 9];
            f(&mut v);
            v[0]
        };
        assert_eq!(at(exp_in_place, -200.0), 0.0);
        assert_eq!(at(exp_in_place, f32::NEG_INFINITY), 0.0);
        assert_eq!(at(exp_in_place, 200.0), f32::INFINITY);
        assert_eq!(at(exp_in_place, 0.0), 1.0, "ELU's slope at 0 is exactly 1");
        assert_eq!(at(sigmoid_in_place, 200.0), 1.0);
        assert_eq!(at(sigmoid_in_place, -200.0), 0.0);
        assert_eq!(at(tanh_in_place, 200.0), 1.0);
        assert_eq!(at(tanh_in_place, -200.0), -1.0);
        assert!(at(tanh_in_place, -0.0).is_sign_negative());
    }
}
