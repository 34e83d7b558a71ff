//! What one camera sample carries: a value for every pass. The integrator fills it and
//! the film filters it into pixels; it belongs to the film, which the integrator
//! already stands above, so no import runs back up.

use glam::Vec3A;

/// Everything the camera ray found at its first hit. Where it hits, `beauty = direct +
/// reflection + transmission` exactly (the sum is formed from these terms) and
/// `background` is 0; where it misses, `beauty = background` = the background colour
/// and every other term is 0. So `beauty − background` is the premultiplied colour
/// (exactly: one of the two is 0).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Sample {
    /// Final colour: what the camera ray sees, the background where it misses.
    pub beauty: Vec3A,
    /// 1 where the camera ray hit something, 0 where it missed.
    pub coverage: f32,
    /// The background colour where the camera ray missed, 0 where it hit.
    pub background: Vec3A,
    /// Ambient + diffuse + specular, shadows applied.
    pub direct: Vec3A,
    /// Reflected colour times `reflectiveColor`.
    pub reflection: Vec3A,
    /// Transmitted colour times `transparentColor`.
    pub transmission: Vec3A,
    /// Diffuse part of `direct` (no ambient).
    pub diffuse_direct: Vec3A,
    /// Specular part of `direct`.
    pub specular_direct: Vec3A,
    /// kd.
    pub albedo: Vec3A,
    /// Fraction of the facing lights' weight that is blocked.
    pub shadow: f32,
    /// Shading normal (after `-shade_back`).
    pub normal: Vec3A,
    /// Distance to the hit, or [`crate::aov::DEPTH_BACKGROUND`].
    pub depth: f32,
    /// World-space (scene) position of the hit, 0 on a miss.
    pub position: Vec3A,
    /// Cryptomatte id of the object hit (only filled when a Cryptomatte pass is
    /// rendered; meaningless where `coverage` is 0).
    pub object_id: u32,
    /// Cryptomatte id of the material hit (likewise).
    pub material_id: u32,
    /// Rays traced for this sample (camera, shadow, secondary).
    pub rays: u32,
}

/// True if every value of `s` that a pass reads is finite.
pub fn is_finite(s: &Sample) -> bool {
    [
        s.beauty,
        s.background,
        s.direct,
        s.reflection,
        s.transmission,
        s.normal,
        s.albedo,
        s.diffuse_direct,
        s.specular_direct,
        s.position,
    ]
    .iter()
    // One vector test for all of them, not three scalar tests each, short-circuited.
    .fold(glam::BVec3A::TRUE, |all, v| all & v.is_finite_mask())
    .all()
        && s.coverage.is_finite()
        && s.shadow.is_finite()
        && s.depth.is_finite()
}

/// Sets every non-finite value of `s` to 0 in place ([`sanitised`]); true when there
/// was one (a sample for the caller to count).
#[inline]
pub fn sanitise(s: &mut Sample) -> bool {
    let bad = !is_finite(s);
    if bad {
        *s = sanitised(s);
    }
    bad
}

/// `s` with every non-finite value (which a valid scene should never produce) set to
/// 0, so that no reader ever sees NaN or Inf and one bad sample cannot spread through
/// the filter.
pub fn sanitised(s: &Sample) -> Sample {
    let v = |c: Vec3A| Vec3A::select(c.is_finite_mask(), c, Vec3A::ZERO);
    let f = |x: f32| if x.is_finite() { x } else { 0.0 };
    Sample {
        beauty: v(s.beauty),
        coverage: f(s.coverage),
        background: v(s.background),
        direct: v(s.direct),
        reflection: v(s.reflection),
        transmission: v(s.transmission),
        diffuse_direct: v(s.diffuse_direct),
        specular_direct: v(s.specular_direct),
        albedo: v(s.albedo),
        shadow: f(s.shadow),
        normal: v(s.normal),
        depth: f(s.depth),
        position: v(s.position),
        object_id: s.object_id,
        material_id: s.material_id,
        rays: s.rays,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A non-finite value in any lane of any vector, or in any scalar, makes the sample
    /// non-finite; `sanitised` mends each of them.
    #[test]
    fn any_non_finite_value_is_found() {
        let vectors: [fn(&mut Sample) -> &mut Vec3A; 10] = [
            |s| &mut s.beauty,
            |s| &mut s.background,
            |s| &mut s.direct,
            |s| &mut s.reflection,
            |s| &mut s.transmission,
            |s| &mut s.normal,
            |s| &mut s.albedo,
            |s| &mut s.diffuse_direct,
            |s| &mut s.specular_direct,
            |s| &mut s.position,
        ];
        let scalars: [fn(&mut Sample) -> &mut f32; 3] = [|s| &mut s.coverage, |s| &mut s.shadow, |s| &mut s.depth];
        let good = Sample { beauty: Vec3A::ONE, coverage: 1.0, depth: 2.0, ..Sample::default() };
        assert!(is_finite(&good));
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            for (field, get) in vectors.iter().enumerate() {
                for lane in 0..3 {
                    let mut s = good;
                    get(&mut s)[lane] = bad;
                    assert!(!is_finite(&s), "vector {field}, lane {lane}, {bad}");
                    assert!(is_finite(&sanitised(&s)));
                }
            }
            for (field, get) in scalars.iter().enumerate() {
                let mut s = good;
                *get(&mut s) = bad;
                assert!(!is_finite(&s), "scalar {field}, {bad}");
                assert!(is_finite(&sanitised(&s)));
            }
        }
    }
}
