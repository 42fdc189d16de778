//! Which way a mesh's triangles are wound, and the fix for a mesh wound
//! the wrong way round.
//!
//! The sign of [`super::MeshSdf`] comes from the winding number, which is
//! +1 inside a mesh wound counter-clockwise seen from outside and −1 inside
//! one wound clockwise: a reversed mesh has no inside at all. Two checks
//! tell them apart:
//! - **Consistency.** In a consistently wound surface, the two triangles
//!   on either side of an edge run along it in opposite directions. An edge
//!   both run along the same way is *inconsistent*.
//! - **Direction.** The signed volume `Σ v0·(v1 × v2) / 6` is the integral
//!   of the winding number over space: positive for an outward mesh,
//!   negative for a reversed one. It is taken about the box's centre so
//!   that the small error of an open mesh does not grow with its distance
//!   from the origin.
//!
//! A mesh with no inconsistent edge and a negative volume is reversed as a
//! whole and every triangle is flipped. A mesh with inconsistent edges is
//! left as it is and reported: which parts are the wrong way round cannot
//! be told from the edges alone.

use std::collections::HashMap;

use glam::Vec3;

/// How a mesh's triangles were wound when it was read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Winding {
    /// Counter-clockwise seen from outside, as the sign needs.
    #[default]
    Outward,
    /// Clockwise seen from outside throughout (inward normals, the winding
    /// number −1 inside); every triangle has been flipped.
    Reversed,
    /// Neighbouring triangles disagree along `edges` shared edges; the mesh
    /// is left as it is, and its inside may be wrong.
    Mixed { edges: usize },
}

/// Finds the orientation of `triangles` (with their vertex indices
/// `indices`, which tell shared edges) and flips every triangle of a mesh
/// that is reversed as a whole.
pub(super) fn orient(triangles: &mut [[Vec3; 3]], indices: &[[usize; 3]]) -> Winding {
    debug_assert_eq!(triangles.len(), indices.len());
    let edges = inconsistent_edges(indices);
    if edges > 0 {
        return Winding::Mixed { edges };
    }
    if signed_volume(triangles) >= 0.0 {
        return Winding::Outward;
    }
    for t in triangles.iter_mut() {
        t.swap(1, 2);
    }
    Winding::Reversed
}

/// Shared edges that both of their triangles run along the same way.
fn inconsistent_edges(indices: &[[usize; 3]]) -> usize {
    // Per undirected edge: uses from its smaller vertex to its larger one,
    // and the other way.
    let mut uses: HashMap<(usize, usize), (u32, u32)> = HashMap::new();
    for t in indices {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            let u = uses.entry((a.min(b), a.max(b))).or_default();
            if a < b {
                u.0 += 1;
            } else {
                u.1 += 1;
            }
        }
    }
    uses.values().filter(|&&(fwd, back)| fwd > 1 || back > 1).count()
}

/// `Σ v0·(v1 × v2) / 6` about the centre of the triangles' box, in f64.
fn signed_volume(triangles: &[[Vec3; 3]]) -> f64 {
    let (lo, hi) =
        triangles.iter().flatten().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let c = ((lo + hi) * 0.5).as_dvec3();
    let v: f64 = triangles
        .iter()
        .map(|t| {
            let [a, b, d] = t.map(|p| p.as_dvec3() - c);
            a.dot(b.cross(d))
        })
        .sum();
    v / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra() -> (Vec<Vec3>, Vec<[usize; 3]>) {
        let v = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        // Counter-clockwise seen from outside.
        let f = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        (v, f)
    }

    fn run(v: &[Vec3], f: &[[usize; 3]]) -> (Vec<[Vec3; 3]>, Winding) {
        let mut t: Vec<[Vec3; 3]> = f.iter().map(|t| t.map(|i| v[i])).collect();
        let o = orient(&mut t, f);
        (t, o)
    }

    #[test]
    fn outward_reversed_and_mixed_tetrahedra() {
        let (v, f) = tetra();
        let (t, o) = run(&v, &f);
        assert_eq!(o, Winding::Outward);
        assert!(signed_volume(&t) > 0.0);
        let reversed: Vec<[usize; 3]> = f.iter().map(|&[a, b, c]| [a, c, b]).collect();
        let (t, o) = run(&v, &reversed);
        assert_eq!(o, Winding::Reversed);
        assert!((signed_volume(&t) - 1.0 / 6.0).abs() < 1e-9);
        let mut mixed = f.clone();
        mixed[3] = [1, 3, 2];
        assert_eq!(run(&v, &mixed).1, Winding::Mixed { edges: 3 });
    }

    #[test]
    fn the_volume_does_not_depend_on_where_the_mesh_is() {
        let (v, f) = tetra();
        let far: Vec<Vec3> = v.iter().map(|p| *p + Vec3::splat(1e4)).collect();
        let (a, b) = (run(&v, &f).0, run(&far, &f).0);
        assert!((signed_volume(&a) - signed_volume(&b)).abs() < 1e-6);
    }
}
