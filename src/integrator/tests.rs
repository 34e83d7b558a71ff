use super::*;

#[test]
fn refraction_obeys_snell() {
    let d = Vec3A::new(1.0, -1.0, 0.0).normalize();
    let t = refract(d, Vec3A::Y, 1.0 / 1.5).unwrap();
    let sin_i = d.x;
    let sin_t = t.x;
    assert!((sin_i / sin_t - 1.5).abs() < 1e-5);
    assert!(t.y < 0.0);
    assert!((t.length() - 1.0).abs() < 1e-6);
}

#[test]
fn ior_one_passes_straight_through() {
    let d = Vec3A::new(0.3, -0.9, 0.1).normalize();
    let t = refract(d, Vec3A::Y, 1.0).unwrap();
    assert!((t - d).length() < 1e-6);
}

#[test]
fn total_internal_reflection_gives_no_ray() {
    // From glass (1.5) to air at 60° from the normal: sin 60° · 1.5 > 1.
    let d = Vec3A::new(libm::sinf(60f32.to_radians()), -libm::cosf(60f32.to_radians()), 0.0);
    assert!(refract(d, Vec3A::Y, 1.5).is_none());
    // Just under the critical angle (41.8°) it still refracts.
    let d = Vec3A::new(libm::sinf(41f32.to_radians()), -libm::cosf(41f32.to_radians()), 0.0);
    assert!(refract(d, Vec3A::Y, 1.5).is_some());
}

#[test]
fn extreme_ior_slab_does_not_reflect_totally_at_random() {
    // Into a medium of IOR 1000 and out through a parallel face: the ray must leave
    // along its original direction. With sin²θ = 1 − cos²θ the exit radicand lost
    // its digits past ~70° and flipped to total internal reflection.
    for degrees in [10.0f32, 45.0, 70.0, 80.0, 85.0, 89.0] {
        let d = Vec3A::new(libm::sinf(degrees.to_radians()), -libm::cosf(degrees.to_radians()), 0.0);
        let inside = refract(d, Vec3A::Y, 1e-3).unwrap();
        let out = refract(inside, Vec3A::Y, 1e3).unwrap_or_else(|| panic!("{degrees}°: total internal reflection"));
        assert!((out - d).length() < 2e-3, "{degrees}°: {out} vs {d}");
    }
}

#[test]
fn the_highlight_is_the_same_bits_on_every_cpu() {
    // An input where glibc's two powf versions disagree (found by trying every float
    // in (0, 1] at the course's exponents): 0x0eda6d03 with FMA, 0x0eda6d02 without.
    // The renderer's value is the latter on every CPU.
    // black_box: a constant call would be folded by the compiler, not run.
    let power = |bits: u32| highlight_power(std::hint::black_box(f32::from_bits(bits)), std::hint::black_box(32.0));
    assert_eq!(power(0x3df9_465f).to_bits(), 0x0eda_6d02);
    assert_eq!(power(0x3e79_465f).to_bits(), 0x1eda_6d02);
    assert_eq!(highlight_power(1.0 + f32::EPSILON, 1e8), 1.0);
}

#[test]
fn reflection_mirrors_about_the_normal() {
    let r = reflect(Vec3A::new(1.0, -1.0, 0.0), Vec3A::Y);
    assert_eq!(r, Vec3A::new(1.0, 1.0, 0.0));
    assert_eq!(reflect(Vec3A::new(1.0, -1.0, 0.0), -Vec3A::Y), r);
}
