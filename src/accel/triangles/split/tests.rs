//! The pieces' boxes hold their triangles, rounding included.

use super::*;

/// Triangles that lie across their boxes in every way: slivers, diagonals, a face of a
/// rotated box, some far from the origin, tiny and huge ones, and one on an axis plane.
fn awkward_triangles() -> Vec<Triangle> {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let mut triangles = Vec::new();
    for i in 0..300 {
        let scale = [1e-3, 1.0, 7.5, 3e4][i % 4];
        let offset = [0.0, 1.0, -250.0, 1e5][i / 4 % 4];
        let mut corner = || Vec3A::new(next() - 0.5, next() - 0.5, next() - 0.5) * scale + Vec3A::splat(offset);
        let (a, b) = (corner(), corner());
        // Every third a sliver: its third corner near the line through the other two.
        let c = if i % 3 == 0 { a.lerp(b, 0.37) + Vec3A::new(1e-3, -2e-3, 5e-4) * scale } else { corner() };
        triangles.push(Triangle { v: [a, b, c] });
    }
    triangles.push(Triangle { v: [Vec3A::new(-1.0, -1.0, 0.0), Vec3A::new(1.0, 0.3, 0.0), Vec3A::new(0.2, 1.0, 0.0)] });
    triangles
}

const FINE: Splits = Splits { pieces: 4, level: 12, slack: 0.0 };

#[test]
fn every_point_of_a_triangle_is_in_a_box_of_its_pieces() {
    let all = awkward_triangles();
    // Each size and place its own mesh, so that the cuts reach every triangle.
    let (mut cut, mut total) = (0, 0);
    for group in 0..16 {
        let triangles: Vec<Triangle> = all.iter().skip(group).step_by(16).copied().collect();
        cut += check_pieces(&triangles);
        total += triangles.len();
    }
    assert!(cut * 10 > total * 9, "only {cut} of {total} triangles were cut");
}

/// Checks that the pieces of `triangles` hold them; how many triangles were cut.
fn check_pieces(triangles: &[Triangle]) -> usize {
    let (boxes, owners) = pieces(triangles, &FINE);
    assert_eq!(boxes.len(), owners.len());
    assert!(owners.windows(2).all(|pair| pair[0] <= pair[1]), "pieces come in triangle order");
    let mut cut = 0;
    for (index, triangle) in triangles.iter().enumerate() {
        let mine: Vec<&Aabb> =
            boxes.iter().zip(&owners).filter(|(_, o)| **o as usize == index).map(|(b, _)| b).collect();
        assert!((1..=FINE.pieces).contains(&mine.len()), "triangle {index}: {} pieces", mine.len());
        cut += usize::from(mine.len() > 1);
        let whole = triangle.bounds();
        for b in &mine {
            assert!(
                b.min.cmpge(whole.min).all() && b.max.cmple(whole.max).all(),
                "triangle {index}: {b:?} outside {whole:?}"
            );
        }
        // Corners, edges and the inside, in exact-enough f64 (the boxes are f32).
        let [a, b, c] = triangle.v.map(Vec3A::as_dvec3);
        let steps = 40;
        for i in 0..=steps {
            for j in 0..=steps - i {
                let (u, v) = (f64::from(i) / f64::from(steps), f64::from(j) / f64::from(steps));
                let p = a + (b - a) * u + (c - a) * v;
                let inside = |bx: &&Aabb| bx.min.as_dvec3().cmple(p).all() && p.cmple(bx.max.as_dvec3()).all();
                assert!(mine.iter().any(inside), "triangle {index} {triangle:?}: point {p} in none of {mine:?}");
            }
        }
    }
    cut
}

#[test]
fn pieces_are_tighter_than_their_triangle() {
    // A diagonal across the unit cube: its box is the cube, its pieces' boxes far less.
    let diagonal = Triangle { v: [Vec3A::ZERO, Vec3A::new(1.0, 1.0, 0.0), Vec3A::ONE] };
    let corner = Triangle { v: [Vec3A::splat(-1.0), Vec3A::splat(-0.9), Vec3A::new(-1.0, -0.9, -1.0)] };
    let (boxes, owners) = pieces(&[diagonal, corner], &FINE);
    let pieces_area: f32 = boxes.iter().zip(&owners).filter(|(_, o)| **o == 0).map(|(b, _)| b.half_area()).sum();
    assert_eq!(owners.iter().filter(|&&o| o == 0).count(), 4);
    assert!(
        pieces_area < 0.7 * diagonal.bounds().half_area(),
        "{pieces_area} against {}",
        diagonal.bounds().half_area()
    );
}

#[test]
fn uncut_and_unfit_triangles_keep_their_own_box() {
    let triangles = awkward_triangles();
    let whole = Splits { pieces: 1, ..FINE };
    let (boxes, owners) = pieces(&triangles, &whole);
    assert_eq!(owners, (0..triangles.len() as u32).collect::<Vec<_>>());
    assert!(boxes.iter().zip(&triangles).all(|(b, t)| *b == t.bounds()));
    // A corner at infinity or NaN: nothing to cut, and the box is the triangle's own.
    for bad in [f32::INFINITY, f32::NAN] {
        let odd = Triangle { v: [Vec3A::ZERO, Vec3A::X, Vec3A::new(0.0, bad, 0.0)] };
        let (boxes, owners) = pieces(&[odd, triangles[1]], &FINE);
        assert_eq!((owners[0], owners[1]), (0, 1), "{bad}: {owners:?}");
        assert_eq!(format!("{:?}", boxes[0]), format!("{:?}", odd.bounds()));
    }
}
