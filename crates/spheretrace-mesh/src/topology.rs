//! Checking a triangle mesh: is every edge shared by exactly two triangles
//! that traverse it in opposite directions (closed, manifold along edges,
//! consistently wound), are there degenerate triangles, and what volume does
//! it enclose.

use std::fmt;

use rayon::prelude::*;

use crate::TriangleMesh;

/// What [`Topology::of`] found.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Topology {
    /// Distinct undirected edges.
    pub edges: usize,
    /// Edges used by one triangle only (holes).
    pub boundary_edges: usize,
    /// Edges used by more than two triangles.
    pub nonmanifold_edges: usize,
    /// Edges used by two triangles that traverse it the same way (winding
    /// flips between them).
    pub misoriented_edges: usize,
    /// Triangles with a repeated vertex or no area (relative to their
    /// longest edge, below 1e-12).
    pub degenerate_triangles: usize,
    /// The enclosed volume, `Σ (a · (b × c)) / 6`: positive when the
    /// triangles face outwards (counter-clockwise seen from outside).
    pub volume: f64,
}

impl Topology {
    /// Checks `mesh`.
    pub fn of(mesh: &TriangleMesh) -> Topology {
        // (low, high, forward) for each triangle edge.
        let mut edges: Vec<(u32, u32, bool)> = mesh
            .triangles
            .par_iter()
            .flat_map_iter(|t| {
                (0..3).map(move |i| {
                    let (a, b) = (t[i], t[(i + 1) % 3]);
                    (a.min(b), a.max(b), a < b)
                })
            })
            .collect();
        edges.par_sort_unstable();
        let mut topo = Topology::default();
        let mut i = 0;
        while i < edges.len() {
            let mut j = i;
            while j < edges.len() && edges[j].0 == edges[i].0 && edges[j].1 == edges[i].1 {
                j += 1;
            }
            topo.edges += 1;
            match j - i {
                1 => topo.boundary_edges += 1,
                2 => {
                    if edges[i].2 == edges[i + 1].2 {
                        topo.misoriented_edges += 1;
                    }
                }
                _ => topo.nonmanifold_edges += 1,
            }
            i = j;
        }
        let p = |i: u32| mesh.positions[i as usize].as_dvec3();
        topo.degenerate_triangles = mesh
            .triangles
            .par_iter()
            .filter(|t| {
                if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                    return true;
                }
                let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
                let longest = (b - a).length_squared().max((c - b).length_squared()).max((a - c).length_squared());
                (b - a).cross(c - a).length() <= 1e-12 * longest
            })
            .count();
        topo.volume = mesh.triangles.par_iter().map(|t| p(t[0]).dot(p(t[1]).cross(p(t[2])))).sum::<f64>() / 6.0;
        topo
    }

    /// Closed and consistently wound: every edge has exactly two triangles,
    /// traversing it in opposite directions.
    pub fn is_watertight(&self) -> bool {
        self.boundary_edges == 0 && self.nonmanifold_edges == 0 && self.misoriented_edges == 0
    }
}

impl fmt::Display for Topology {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_watertight() {
            write!(f, "watertight")?;
        } else {
            write!(
                f,
                "not watertight ({} boundary, {} non-manifold, {} misoriented edges)",
                self.boundary_edges, self.nonmanifold_edges, self.misoriented_edges
            )?;
        }
        if self.degenerate_triangles > 0 {
            write!(f, ", {} degenerate triangles", self.degenerate_triangles)?;
        }
        Ok(())
    }
}
