//! The pure functions behind each tonemap stage, from their published
//! formulas. Operators take scene-linear RGB and return display-linear RGB
//! (mostly in [0, 1]); transfers encode one display-linear value.

/// Clamp to [0, 1]; NaN stays NaN so the quantiser can turn it into 0.
#[inline]
pub fn clamp01(x: f32) -> f32 {
    x.clamp(0.0, 1.0)
}

/// Reinhard: `x / (1 + x)` (negative input clamped to 0).
pub fn reinhard(x: f32) -> f32 {
    let x = x.max(0.0);
    x / (1.0 + x)
}

/// Extended Reinhard with white point `w`: `x (1 + x / w²) / (1 + x)`;
/// `w` maps to exactly 1.
pub fn reinhard_extended(x: f32, white: f32) -> f32 {
    let x = x.max(0.0);
    x * (1.0 + x / (white * white)) / (1.0 + x)
}

/// Krzysztof Narkowicz's 2015 fit of the ACES filmic curve:
/// `x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14)`, clamped to [0, 1].
/// As published, without the 0.6 pre-exposure some ports add (use
/// `exposure = log2(0.6)` for that).
pub fn aces_narkowicz(x: f32) -> f32 {
    let x = x.max(0.0);
    clamp01((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14))
}

/// AgX base (Troy Sobotka's, as in Blender; the minimal GLSL form by
/// Benjamin Wrensch that three.js also follows): inset matrix, log2 encoding
/// over [-12.47393, 4.026069] EV, the 6th-order polynomial sigmoid, outset
/// matrix, then the 2.2 power that undoes the sigmoid's display encoding, so
/// the result is display-linear and takes the sRGB transfer like the rest.
pub fn agx(rgb: [f32; 3]) -> [f32; 3] {
    const MIN_EV: f32 = -12.47393;
    const MAX_EV: f32 = 4.026069;
    let inset = mul(&AGX_INSET, rgb);
    let encoded = inset.map(|v| {
        // Tiny floor keeps log2 finite for black and out-of-gamut negatives.
        let ev = libm::log2f(v.max(1e-10)).clamp(MIN_EV, MAX_EV);
        agx_sigmoid((ev - MIN_EV) / (MAX_EV - MIN_EV))
    });
    mul(&AGX_OUTSET, encoded).map(|v| libm::powf(clamp01(v), 2.2))
}

/// The polynomial approximation of AgX's default contrast sigmoid.
pub fn agx_sigmoid(x: f32) -> f32 {
    let x2 = x * x;
    let x4 = x2 * x2;
    15.5 * x4 * x2 - 40.14 * x4 * x + 31.96 * x4 - 6.868 * x2 * x + 0.4298 * x2 + 0.1191 * x - 0.00232
}

/// AgX inset matrix, rows (the GLSL source lists it column by column).
#[allow(clippy::excessive_precision)] // the published digits, kept as published
const AGX_INSET: [[f32; 3]; 3] = [
    [0.842_479_06, 0.078_433_6, 0.079_223_745],
    [0.042_328_242, 0.878_468_6, 0.079_166_13],
    [0.042_375_655, 0.078_433_6, 0.879_142_97],
];

/// AgX outset (inverse inset) matrix, rows.
#[allow(clippy::excessive_precision)] // the published digits, kept as published
const AGX_OUTSET: [[f32; 3]; 3] = [
    [1.196_879, -0.098_020_88, -0.099_029_74],
    [-0.052_896_85, 1.151_903_1, -0.098_961_18],
    [-0.052_971_635, -0.098_043_45, 1.151_073_7],
];

fn mul(m: &[[f32; 3]; 3], v: [f32; 3]) -> [f32; 3] {
    m.map(|row| row[0] * v[0] + row[1] * v[1] + row[2] * v[2])
}

/// Khronos PBR Neutral (2024): linear below 0.76, a hyperbolic shoulder
/// above, and desaturation towards white in proportion to the compression.
pub fn pbr_neutral(rgb: [f32; 3]) -> [f32; 3] {
    const START_COMPRESSION: f32 = 0.8 - 0.04;
    const DESATURATION: f32 = 0.15;
    let x = rgb[0].min(rgb[1]).min(rgb[2]);
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    let color = rgb.map(|c| c - offset);
    let peak = color[0].max(color[1]).max(color[2]);
    if peak < START_COMPRESSION {
        return color.map(clamp01);
    }
    let d = 1.0 - START_COMPRESSION;
    let new_peak = 1.0 - d * d / (peak + d - START_COMPRESSION);
    let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    color.map(|c| {
        let scaled = c * new_peak / peak;
        clamp01(scaled + (new_peak - scaled) * g)
    })
}

/// The piecewise sRGB encoding (IEC 61966-2-1).
pub fn srgb_encode(x: f32) -> f32 {
    if x <= 0.003_130_8 { 12.92 * x } else { 1.055 * libm::powf(x, 1.0 / 2.4) - 0.055 }
}

/// A pure power-law encoding: `x^(1/gamma)`.
pub fn gamma_encode(x: f32, gamma: f32) -> f32 {
    libm::powf(x, 1.0 / gamma)
}

/// The course's quantiser: `(x * 255) as u8`, truncating toward zero,
/// saturating at 0 and 255, NaN to 0.
#[inline]
pub fn quantise_truncate(x: f32) -> u8 {
    (x * 255.0) as u8
}

/// Round to the nearest byte (half away from zero), saturating, NaN to 0.
#[inline]
pub fn quantise_round(x: f32) -> u8 {
    (x * 255.0).round() as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f32, b: f32, tol: f32) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn reinhard_values() {
        assert_eq!(reinhard(0.0), 0.0);
        assert_eq!(reinhard(1.0), 0.5);
        assert_eq!(reinhard(3.0), 0.75);
        assert_eq!(reinhard(-2.0), 0.0);
    }

    #[test]
    fn reinhard_extended_maps_white_to_one() {
        assert!(close(reinhard_extended(4.0, 4.0), 1.0, 1e-6));
        // 1 (1 + 1/16) / 2 = 0.53125
        assert!(close(reinhard_extended(1.0, 4.0), 0.53125, 1e-6));
    }

    #[test]
    fn aces_values() {
        assert_eq!(aces_narkowicz(0.0), 0.0);
        // 1 * 2.54 / (3.02 + 0.14) = 0.803797...
        assert!(close(aces_narkowicz(1.0), 2.54 / 3.16, 1e-6));
        assert_eq!(aces_narkowicz(1000.0), 1.0);
        // 0.18 * (2.51*0.18 + 0.03) / (0.18 * (2.43*0.18 + 0.59) + 0.14)
        let mid = 0.18 * (2.51 * 0.18 + 0.03) / (0.18 * (2.43 * 0.18 + 0.59) + 0.14);
        assert!(close(aces_narkowicz(0.18), mid, 1e-6));
    }

    #[test]
    fn agx_sigmoid_endpoints_and_grey() {
        // Polynomial at 0 and 1, straight from the coefficients.
        assert!(close(agx_sigmoid(0.0), -0.00232, 1e-7));
        let at_one = 15.5 - 40.14 + 31.96 - 6.868 + 0.4298 + 0.1191 - 0.00232;
        assert!(close(agx_sigmoid(1.0), at_one, 1e-5));
        // Neutral greys stay neutral; black maps to (almost) black; the
        // matrices are near-inverse, so 18% grey lands at the sigmoid of its
        // log position, raised to 2.2.
        let grey = agx([0.18; 3]);
        assert!(close(grey[0], grey[1], 1e-3) && close(grey[1], grey[2], 1e-3), "{grey:?}");
        let t = (libm::log2f(0.18) + 12.47393) / (4.026069 + 12.47393);
        assert!(close(grey[0], libm::powf(agx_sigmoid(t), 2.2), 2e-3), "{grey:?}");
        assert!(agx([0.0; 3])[0] < 1e-3);
        assert!(agx([100.0; 3])[0] > 0.95);
    }

    #[test]
    fn agx_matrices_are_inverses() {
        for i in 0..3 {
            let e = [0, 1, 2].map(|j| if i == j { 1.0 } else { 0.0 });
            let back = mul(&AGX_OUTSET, mul(&AGX_INSET, e));
            for j in 0..3 {
                assert!(close(back[j], e[j], 1e-5), "{back:?}");
            }
        }
    }

    #[test]
    fn pbr_neutral_values() {
        // Below the knee only the toe offset applies: x - 6.25 x² at x = 0.05.
        let low = pbr_neutral([0.05, 0.5, 0.7]);
        let offset = 0.05 - 6.25 * 0.05 * 0.05;
        assert!(close(low[1], 0.5 - offset, 1e-6));
        // Offset 0.04 above 0.08; peak 0.96 compresses to
        // 1 - 0.24² / (0.96 + 0.24 - 0.76) = 0.869090...
        let grey = pbr_neutral([1.0; 3]);
        assert!(close(grey[0], 1.0 - 0.0576 / 0.44, 1e-5), "{grey:?}");
        assert!(pbr_neutral([1e6; 3])[0] <= 1.0);
    }

    #[test]
    fn srgb_values() {
        assert_eq!(srgb_encode(0.0), 0.0);
        assert!(close(srgb_encode(0.002), 0.02584, 1e-6));
        assert!(close(srgb_encode(1.0), 1.0, 1e-6));
        assert!(close(srgb_encode(0.18), 0.461_356, 1e-5));
        assert!(close(gamma_encode(0.25, 2.0), 0.5, 1e-7));
    }

    #[test]
    fn quantisers() {
        assert_eq!(quantise_truncate(0.999), 254);
        assert_eq!(quantise_round(0.999), 255);
        assert_eq!(quantise_truncate(f32::NAN), 0);
        assert_eq!(quantise_round(f32::NAN), 0);
        assert_eq!(quantise_truncate(7.0), 255);
        assert_eq!(quantise_round(-1.0), 0);
        assert_eq!(quantise_round(0.5 / 255.0), 1);
    }
}
