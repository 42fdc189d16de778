//! From surface cells to triangles: one vertex per surface patch of a cell,
//! one quad per sign-changing edge, each quad split into two triangles.
//!
//! # Patches
//!
//! A cell's sign-changing edges are grouped into patches the way marching
//! cubes would draw them: on each face, the crossings are joined in pairs
//! by contour segments (two crossings: one segment; four, an ambiguous
//! face: the asymptotic decider picks the pairing from the face's four
//! values alone, so both cells that share the face agree), and a patch is a
//! loop of segments. Each patch gets its own vertex, so two sheets passing
//! through one cell are not pinched into one vertex. Where a patch on each
//! side of an ambiguous face would hold both of its segments (sheets closer
//! than a cell), the face's pairing is swapped for both cells
//! ([`resolve_double_passes`]).
//!
//! # Quads and winding
//!
//! Each edge whose ends differ in sign is shared by four cells, and the
//! quad joins their vertices for that edge, ordered counter-clockwise seen
//! from the outside end of the edge. Every vertex lies strictly inside its
//! cell, so seen along the edge the four vertices lie in four different
//! quadrants around it: the quad is a simple quadrilateral wound the right
//! way, and at least one of its diagonals splits it into two triangles that
//! both face outwards with non-zero area.

use glam::{DVec3, Vec3};
use rayon::prelude::*;
use spheretrace_core::Program;

use crate::probe::{self, Probe};
use crate::qef;
use crate::sparse::{cells_around, corner_offset, edge_between, edge_corners, inside, key, Cell, Lattice};
use crate::Mode;

/// Vertices keep this fraction of a cell away from its faces (see the
/// module docs: strictly inside is what rules out flipped and degenerate
/// triangles).
pub const MARGIN: f32 = 0.01;

/// No patch on this edge.
const NONE: u8 = u8::MAX;

/// A cell's patches: the patch of each edge and how many there are.
#[derive(Clone, Copy, Debug)]
pub struct Patches {
    pub of_edge: [u8; 12],
    pub count: u8,
}

/// Groups the sign-changing edges of a cell with corner values `d` into
/// patches (see the module docs). Bit `2·axis + side` of `flips` swaps the
/// decider's pairing on that face (see [`resolve_double_passes`]).
pub fn patches(d: &[f32; 8], flips: u8) -> Patches {
    let mut parent: [usize; 12] = std::array::from_fn(|e| e);
    fn find(parent: &mut [usize; 12], mut e: usize) -> usize {
        while parent[e] != e {
            parent[e] = parent[parent[e]];
            e = parent[e];
        }
        e
    }
    let mut join = |a: usize, b: usize| {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        parent[ra.max(rb)] = ra.min(rb);
    };
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        for side in 0..2 {
            // The face's corners in a fixed cyclic order, the same for the
            // cell on either side of it.
            let q0 = side << axis;
            let q = [q0, q0 | 1 << u, q0 | 1 << u | 1 << v, q0 | 1 << v];
            let edges = [0, 1, 2, 3].map(|i| edge_between(q[i], q[(i + 1) % 4]));
            let crossing = [0, 1, 2, 3].map(|i| inside(d[q[i]]) != inside(d[q[(i + 1) % 4]]));
            match crossing.iter().filter(|&&c| c).count() {
                2 => {
                    let mut it = (0..4).filter(|&i| crossing[i]);
                    if let (Some(a), Some(b)) = (it.next(), it.next()) {
                        join(edges[a], edges[b]);
                    }
                }
                4 => {
                    let f = q.map(|c| d[c] as f64);
                    // The value at the saddle of the bilinear interpolant.
                    let saddle = (f[0] * f[2] - f[1] * f[3]) / (f[0] + f[2] - f[1] - f[3]);
                    // A NaN (a zero denominator) counts as inside, on both sides.
                    let saddle_inside = saddle < 0.0 || saddle.is_nan();
                    let flip = flips >> (2 * axis + side) & 1 == 1;
                    if (saddle_inside == inside(d[q[0]])) != flip {
                        // q0 and q2 are joined across the face: the segments
                        // cut off q1 (edges 0, 1) and q3 (edges 2, 3).
                        join(edges[0], edges[1]);
                        join(edges[2], edges[3]);
                    } else {
                        join(edges[3], edges[0]);
                        join(edges[1], edges[2]);
                    }
                }
                _ => {}
            }
        }
    }
    let mut of_edge = [NONE; 12];
    let mut root_patch = [NONE; 12];
    let mut count = 0u8;
    for (e, patch) in of_edge.iter_mut().enumerate() {
        let (a, b) = edge_corners(e);
        if inside(d[a]) != inside(d[b]) {
            let r = find(&mut parent, e);
            if root_patch[r] == NONE {
                root_patch[r] = count;
                count += 1;
            }
            *patch = root_patch[r];
        }
    }
    Patches { of_edge, count }
}

/// The step of the central differences inside primitives, as a fraction of
/// a cell: small, so that normals stay those of the face they are on up to
/// very near an edge.
pub const GRADIENT_STEP: f32 = 1e-3;

/// The root search along an edge stops within this fraction of a cell of
/// zero.
const ROOT_TOLERANCE: f32 = 1e-4;

/// A cell's patches and the index of its first vertex.
#[derive(Clone, Copy, Debug)]
pub struct CellVertices {
    pub patches: Patches,
    pub first: u32,
}

/// The vertex of every patch of every cell, cell by cell in the order of
/// `cells`, and each cell's patches and first vertex.
pub fn vertices(
    program: &Program,
    lattice: &Lattice,
    cells: &[Cell],
    index: &CellIndex,
    mode: Mode,
) -> (Vec<Vec3>, Vec<CellVertices>) {
    let crossings = edge_crossings(program, lattice, cells, mode);
    // The crossing on edge `e` of `cell`, from the edge's owner.
    let lookup = |cell: &Cell, e: usize| -> Crossing {
        let (axis, bu, bv) = (e / 4, e & 1, e >> 1 & 1);
        let mut owner = cell.index;
        for (a, bit) in [((axis + 1) % 3, bu), ((axis + 2) % 3, bv)] {
            match owner[a].checked_sub(1 - bit as u32) {
                Some(i) => owner[a] = i,
                None => return Crossing::NONE,
            }
        }
        index.get(&key(owner)).map_or(Crossing::NONE, |&i| crossings[i as usize][axis])
    };
    let all = resolve_double_passes(lattice, cells, index);
    let mut n = 0u32;
    let info: Vec<CellVertices> = all
        .iter()
        .map(|&patches| {
            let first = n;
            n += patches.count as u32;
            CellVertices { patches, first }
        })
        .collect();
    let mut positions: Vec<Vec3> = cells
        .par_iter()
        .zip(&all)
        .flat_map_iter(|(cell, patches)| {
            (0..patches.count).map(move |p| place(lattice, cell, patches, p, mode, |e| lookup(cell, e)))
        })
        .collect();
    let origins: Vec<Vec3> = cells
        .iter()
        .zip(&all)
        .flat_map(|(c, p)| std::iter::repeat_n(lattice.point(c.index), p.count as usize))
        .collect();
    project(program, lattice.h, &mut positions, &origins);
    retry_far(program, lattice, cells, &info, &mut positions, |cell, e| lookup(cell, e));
    (positions, info)
}

/// A vertex further than this fraction of a cell from the surface after
/// [`project`] is tried again from other starts ([`retry_far`]).
const RETRY: f32 = 0.01;

/// Vertices that the QEF and Newton leave off the surface (a feature
/// thinner than the cell, where a misleading plane or the cell's walls stop
/// the steps) are tried again from the patch's mass point and from each of
/// its crossings, moved just inside the cell, and the candidate nearest the
/// surface is kept.
fn retry_far(
    program: &Program,
    lattice: &Lattice,
    cells: &[Cell],
    info: &[CellVertices],
    positions: &mut [Vec3],
    lookup: impl Fn(&Cell, usize) -> Crossing,
) {
    let h = lattice.h;
    let d = probe::values(program, positions);
    let m = MARGIN as f64;
    let (mut owner, mut starts, mut origins) = (Vec::new(), Vec::new(), Vec::new());
    let mut best: Vec<(usize, f32)> = Vec::new();
    for (v, &dv) in d.iter().enumerate() {
        if dv.abs() <= RETRY * h || !dv.is_finite() {
            continue;
        }
        // The cell holding vertex v: every cell has at least one patch.
        let ci = info.partition_point(|c| c.first as usize <= v) - 1;
        let cell = &cells[ci];
        let patch = (v - info[ci].first as usize) as u8;
        let crossings = patch_crossings(&info[ci].patches, patch, |e| lookup(cell, e));
        let mass = crossings.iter().map(|c| c.0).sum::<DVec3>() / crossings.len().max(1) as f64;
        let origin = lattice.point(cell.index);
        for x in std::iter::once(mass).chain(crossings.iter().map(|c| c.0)) {
            owner.push(best.len());
            starts.push(origin + x.clamp(DVec3::splat(m), DVec3::splat(1.0 - m)).as_vec3() * h);
            origins.push(origin);
        }
        best.push((v, dv.abs()));
    }
    if starts.is_empty() {
        return;
    }
    project(program, h, &mut starts, &origins);
    let dc = probe::values(program, &starts);
    for ((&o, &x), &dx) in owner.iter().zip(&starts).zip(&dc) {
        let (v, err) = &mut best[o];
        if dx.abs() < *err {
            *err = dx.abs();
            positions[*v] = x;
        }
    }
}

/// The crossings on the edges of patch `p` of a cell, in cell units
/// (`[0, 1]³`), with their unit normals; `crossing(e)` gives the crossing
/// on edge `e`.
fn patch_crossings(patches: &Patches, p: u8, crossing: impl Fn(usize) -> Crossing) -> Crossings {
    let mut out = Crossings { at: [(DVec3::ZERO, DVec3::ZERO); 12], len: 0 };
    for e in (0..12).filter(|&e| patches.of_edge[e] == p) {
        let (a, b) = edge_corners(e);
        let c = crossing(e);
        let t = if c.t.is_finite() { c.t as f64 } else { 0.5 };
        let (oa, ob) = (corner_offset(a), corner_offset(b));
        let pa = DVec3::new(oa[0] as f64, oa[1] as f64, oa[2] as f64);
        let pb = DVec3::new(ob[0] as f64, ob[1] as f64, ob[2] as f64);
        out.at[out.len] = (pa + (pb - pa) * t, c.normal.as_dvec3());
        out.len += 1;
    }
    out
}

/// A patch's crossings (at most one per edge of the cell), without a heap
/// allocation per vertex.
struct Crossings {
    at: [(DVec3, DVec3); 12],
    len: usize,
}

impl std::ops::Deref for Crossings {
    type Target = [(DVec3, DVec3)];

    fn deref(&self) -> &[(DVec3, DVec3)] {
        &self.at[..self.len]
    }
}

/// Pulls each vertex onto the surface by Newton steps kept inside its cell
/// (whose lowest corner is in `origins`): a step that leaves it is cut back
/// to it, and the next starts from there. A sharp feature found by the QEF
/// is already on the surface and stays; a QEF point that clamping or a
/// misleading normal took off it, and every smooth-mode mass point, moves
/// onto it. The vertices are stepped in batches, in lockstep.
fn project(program: &Program, h: f32, positions: &mut [Vec3], origins: &[Vec3]) {
    let delta = GRADIENT_STEP * h;
    let tol = ROOT_TOLERANCE * h;
    positions.par_chunks_mut(probe::CHUNK).zip(origins.par_chunks(probe::CHUNK)).for_each_init(
        Probe::new,
        |probe, (xs, os)| {
            let mut active: Vec<usize> = (0..xs.len()).collect();
            let mut dg = Vec::with_capacity(xs.len());
            for _ in 0..PROJECTION_STEPS {
                if active.is_empty() {
                    break;
                }
                probe.values_and_gradients(program, active.iter().map(|&i| xs[i]), delta, &mut dg);
                let mut done = vec![false; active.len()];
                for (j, (&i, &(d, g))) in active.iter().zip(&dg).enumerate() {
                    let g2 = g.length_squared();
                    if !(g2 > 1e-12 && d.is_finite()) || d.abs() <= tol {
                        done[j] = true;
                        continue;
                    }
                    let (lo, hi) = (os[i] + MARGIN * h, os[i] + (1.0 - MARGIN) * h);
                    xs[i] = (xs[i] - g * (d / g2)).clamp(lo, hi);
                }
                let mut j = 0;
                active.retain(|_| {
                    j += 1;
                    !done[j - 1]
                });
            }
        },
    );
}

/// Iterations of the root search along an edge.
const ROOT_STEPS: usize = 12;

/// The state of the root search on one edge from `a` (value `da`) to `b`
/// (value `db`, of the other sign): regula falsi with the Illinois fix,
/// since a distance field is often far from linear along an edge (near a
/// box's edge it bends where another face takes over), and a linear guess
/// there would put the crossing on the wrong face. Many edges are searched
/// in lockstep, one batch of samples per step ([`crossings_of`]).
#[derive(Clone, Copy)]
struct RootSearch {
    a: Vec3,
    b: Vec3,
    t0: f64,
    t1: f64,
    f0: f64,
    f1: f64,
    side: i8,
    t: f64,
    done: bool,
}

impl RootSearch {
    fn new(a: Vec3, b: Vec3, da: f32, db: f32) -> RootSearch {
        let (f0, f1) = (da as f64, db as f64);
        RootSearch { a, b, t0: 0.0, t1: 1.0, f0, f1, side: 0, t: f0 / (f0 - f1), done: false }
    }

    /// The next point to sample.
    fn next(&mut self) -> Vec3 {
        let (t0, t1) = (self.t0, self.t1);
        let mut t = (t0 - self.f0 * (t1 - t0) / (self.f1 - self.f0)).clamp(t0, t1);
        if !t.is_finite() {
            t = 0.5 * (t0 + t1);
        }
        self.t = t;
        self.a + (self.b - self.a) * t as f32
    }

    /// Takes the value `f` at the point of [`RootSearch::next`].
    fn take(&mut self, f: f32, tol: f32) {
        if f.abs() <= tol {
            self.done = true;
            return;
        }
        let f = f as f64;
        if inside(f as f32) == inside(self.f0 as f32) {
            (self.t0, self.f0) = (self.t, f);
            if self.side == -1 {
                self.f1 *= 0.5;
            }
            self.side = -1;
        } else {
            (self.t1, self.f1) = (self.t, f);
            if self.side == 1 {
                self.f0 *= 0.5;
            }
            self.side = 1;
        }
    }
}

/// The crossings of a batch of edges: the root searches in lockstep, then
/// (in sharp mode) the unit normals at the crossings, all in batches.
fn crossings_of(
    program: &Program,
    probe: &mut Probe,
    searches: &mut [RootSearch],
    tol: f32,
    delta: f32,
    mode: Mode,
) -> Vec<Crossing> {
    let mut active: Vec<usize> = (0..searches.len()).collect();
    let mut points = Vec::with_capacity(searches.len());
    for _ in 0..ROOT_STEPS {
        if active.is_empty() {
            break;
        }
        points.clear();
        points.extend(active.iter().map(|&i| searches[i].next()));
        let d = probe.values(program, points.iter().copied());
        for (&i, &f) in active.iter().zip(d) {
            searches[i].take(f, tol);
        }
        active.retain(|&i| !searches[i].done);
    }
    let at: Vec<Vec3> = searches.iter().map(|s| s.a + (s.b - s.a) * s.t as f32).collect();
    let normals: Vec<Vec3> = match mode {
        Mode::Sharp => {
            let mut g = Vec::with_capacity(at.len());
            probe.values_and_gradients(program, at.iter().copied(), delta, &mut g);
            g.into_iter().map(|(_, g)| g.normalize_or_zero()).collect()
        }
        Mode::Smooth => vec![Vec3::ZERO; at.len()],
    };
    searches.iter().zip(normals).map(|(s, normal)| Crossing { t: s.t as f32, normal }).collect()
}

/// Newton steps that pull a smooth-mode vertex onto the surface.
const PROJECTION_STEPS: usize = 8;

/// The face `(axis, side)`'s two contour segments as pairs of edges,
/// when it is ambiguous (four crossings). Edges 0 and 2 of the face lie in
/// different segments whichever way they are paired.
fn face_segments(d: &[f32; 8], axis: usize, side: usize) -> Option<[(usize, usize); 2]> {
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let q0 = side << axis;
    let q = [q0, q0 | 1 << u, q0 | 1 << u | 1 << v, q0 | 1 << v];
    let ambiguous = (0..4).all(|i| inside(d[q[i]]) != inside(d[q[(i + 1) % 4]]));
    if !ambiguous {
        return None;
    }
    let edges = [0, 1, 2, 3].map(|i| edge_between(q[i], q[(i + 1) % 4]));
    Some([(edges[0], edges[1]), (edges[2], edges[3])])
}

/// Whether one patch of the cell holds both segments of an ambiguous face.
fn double_pass(p: &Patches, d: &[f32; 8], axis: usize, side: usize) -> bool {
    face_segments(d, axis, side).is_some_and(|[(a, _), (c, _)]| p.of_edge[a] == p.of_edge[c])
}

/// The patches of every cell, with the pairing swapped on ambiguous faces
/// where one patch on each side would hold both of the face's segments:
/// those two vertices would be joined by two quads' edges, an edge with
/// four triangles. Any pairing that both cells of a face share keeps the
/// mesh closed; the decider's is the default, and the swap is kept only
/// where it removes the double pass on at least one side.
fn resolve_double_passes(lattice: &Lattice, cells: &[Cell], index: &CellIndex) -> Vec<Patches> {
    let mut all: Vec<Patches> = cells.par_iter().map(|c| patches(&c.d, 0)).collect();
    let mut flips = vec![0u8; cells.len()];
    // (lower cell, upper cell, axis) of each face that needs a swap.
    let bad: Vec<(usize, usize, usize)> = cells
        .par_iter()
        .enumerate()
        .flat_map_iter(|(i, cell)| {
            let all = &all;
            (0..3).filter_map(move |axis| {
                if !double_pass(&all[i], &cell.d, axis, 1) {
                    return None;
                }
                let mut n = cell.index;
                n[axis] += 1;
                if n[axis] >= lattice.cells[axis] {
                    return None;
                }
                let j = *index.get(&key(n))? as usize;
                double_pass(&all[j], &cells[j].d, axis, 0).then_some((i, j, axis))
            })
        })
        .collect();
    for &(i, j, axis) in &bad {
        flips[i] |= 1 << (2 * axis + 1);
        flips[j] |= 1 << (2 * axis);
    }
    for &(i, j, axis) in &bad {
        let (pi, pj) = (patches(&cells[i].d, flips[i]), patches(&cells[j].d, flips[j]));
        if double_pass(&pi, &cells[i].d, axis, 1) && double_pass(&pj, &cells[j].d, axis, 0) {
            // The swap does not help here: keep the decider's pairing.
            flips[i] &= !(1 << (2 * axis + 1));
            flips[j] &= !(1 << (2 * axis));
        }
    }
    for &(i, j, _) in &bad {
        all[i] = patches(&cells[i].d, flips[i]);
        all[j] = patches(&cells[j].d, flips[j]);
    }
    all
}

/// Where the surface crosses an edge: the fraction along it from its
/// start corner, and the unit normal there (sharp mode only).
#[derive(Clone, Copy, Debug)]
pub struct Crossing {
    pub t: f32,
    pub normal: Vec3,
}

impl Crossing {
    const NONE: Crossing = Crossing { t: f32::NAN, normal: Vec3::ZERO };
}

/// The index of each cell in the sorted cell list, by [`key`].
pub type CellIndex = std::collections::HashMap<u64, u32>;

/// The crossings of each cell's three owned edges (edge `axis·4 + 3`, the
/// one at its far corner along the two other axes), found once per edge
/// though four cells use each.
fn edge_crossings(program: &Program, lattice: &Lattice, cells: &[Cell], mode: Mode) -> Vec<[Crossing; 3]> {
    let h = lattice.h;
    // A few hundred cells at a time, so that the searches' state is held
    // for one chunk per thread, not for the whole mesh.
    cells
        .par_chunks(probe::CHUNK / 8)
        .map_init(Probe::new, |probe, chunk| {
            let mut searches = Vec::with_capacity(chunk.len() * 3);
            for cell in chunk {
                for axis in 0..3 {
                    let e = axis * 4 + 3;
                    if cell.edge_crosses(e) {
                        let (a, b) = edge_corners(e);
                        let corner = |c: usize| {
                            let o = corner_offset(c);
                            lattice.point([cell.index[0] + o[0], cell.index[1] + o[1], cell.index[2] + o[2]])
                        };
                        searches.push(RootSearch::new(corner(a), corner(b), cell.d[a], cell.d[b]));
                    }
                }
            }
            let found = crossings_of(program, probe, &mut searches, ROOT_TOLERANCE * h, GRADIENT_STEP * h, mode);
            let mut next = found.into_iter();
            chunk
                .iter()
                .map(|cell| {
                    std::array::from_fn(|axis| {
                        if cell.edge_crosses(axis * 4 + 3) {
                            next.next().unwrap_or(Crossing::NONE)
                        } else {
                            Crossing::NONE
                        }
                    })
                })
                .collect::<Vec<[Crossing; 3]>>()
        })
        .flatten_iter()
        .collect()
}

/// Where patch `p` of `cell` starts its vertex (before [`project`]);
/// `crossing(e)` gives the crossing on edge `e`.
fn place(
    lattice: &Lattice,
    cell: &Cell,
    patches: &Patches,
    p: u8,
    mode: Mode,
    crossing: impl Fn(usize) -> Crossing,
) -> Vec3 {
    let origin = lattice.point(cell.index);
    let h = lattice.h;
    // Crossings in cell units, [0, 1]³, with their normals.
    let crossings = patch_crossings(patches, p, crossing);
    let mass = crossings.iter().map(|c| c.0).sum::<DVec3>() / crossings.len().max(1) as f64;
    let to_world = |x: DVec3| origin + x.as_vec3() * h;
    let start = match mode {
        Mode::Sharp => {
            let mut planes = Crossings { at: [(DVec3::ZERO, DVec3::ZERO); 12], len: 0 };
            for &c in crossings.iter().filter(|c| c.1 != DVec3::ZERO) {
                planes.at[planes.len] = c;
                planes.len += 1;
            }
            let x = qef::solve(&planes, mass);
            if x.is_finite() {
                x
            } else {
                mass
            }
        }
        Mode::Smooth => mass,
    };
    // Kept strictly inside the cell; [`project`] then pulls it onto the
    // surface.
    let m = MARGIN as f64;
    to_world(start.clamp(DVec3::splat(m), DVec3::splat(1.0 - m)))
}

/// The triangles: a quad per sign-changing edge owned by a cell (the edge
/// at its far corner along the two other axes, so each edge has one
/// owner), split along the better diagonal.
pub fn triangles(
    program: &Program,
    lattice: &Lattice,
    cells: &[Cell],
    index: &CellIndex,
    info: &[CellVertices],
    positions: &[Vec3],
    mode: Mode,
) -> Vec<[u32; 3]> {
    let delta = GRADIENT_STEP * lattice.h;
    // A few hundred cells at a time: their quads, then their triangles, so
    // that only one chunk's quads per thread are held at once.
    let quads_of = |cell: &Cell, out: &mut Vec<([u32; 4], DVec3)>| {
        for axis in 0..3 {
            let e = axis * 4 + 3;
            if !cell.edge_crosses(e) {
                continue;
            }
            let around = cells_around(cell.index, e);
            // The edge's index in each of the four cells: its bits
            // along u and v flip with the side the cell is on.
            let edge_in = [e, axis * 4 + 2, axis * 4, axis * 4 + 1];
            let mut quad = [0u32; 4];
            let mut complete = true;
            for (slot, (n, &ne)) in around.iter().zip(&edge_in).enumerate() {
                let found = lattice.contains_cell(*n).then(|| index.get(&key(n.map(|x| x as u32)))).flatten();
                let Some(&i) = found else {
                    complete = false;
                    break;
                };
                let CellVertices { patches, first } = info[i as usize];
                if patches.of_edge[ne] == NONE {
                    complete = false;
                    break;
                }
                quad[slot] = first + patches.of_edge[ne] as u32;
            }
            if !complete {
                continue;
            }
            let (a, _) = edge_corners(e);
            // Counter-clockwise around +axis as listed; reversed when the
            // edge runs from outside to inside.
            let mut dir = DVec3::ZERO;
            if inside(cell.d[a]) {
                dir[axis] = 1.0;
            } else {
                dir[axis] = -1.0;
                quad.reverse();
            }
            out.push((quad, dir));
        }
    };
    cells
        .par_chunks(probe::CHUNK / 8)
        .map_init(
            || (Probe::new(), Vec::new()),
            |(probe, quads), chunk| {
                quads.clear();
                for cell in chunk {
                    quads_of(cell, quads);
                }
                split_all(program, probe, positions, quads, mode, delta)
            },
        )
        .flatten_iter()
        .collect()
}

/// The cosine of the angle between a quad's two halves above which sharp
/// mode treats it as flat (about 8°).
const FLAT_QUAD: f64 = 0.99;

/// Splits quads wound counter-clockwise around their `dir` into two
/// triangles each. Of the two diagonals, one whose triangles both face
/// along `dir`; where both do, in sharp mode the one whose triangles agree
/// best with the field's normal at their centres (the diagonal that runs
/// along a crease) unless the quad is nearly flat, and otherwise the
/// shorter.
fn split_all(
    program: &Program,
    probe: &mut Probe,
    positions: &[Vec3],
    quads: &[([u32; 4], DVec3)],
    mode: Mode,
    delta: f32,
) -> Vec<[u32; 3]> {
    let p = |i: u32| positions[i as usize].as_dvec3();
    let normal = |t: [u32; 3]| (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]));
    let splits = |q: [u32; 4]| [[[q[0], q[1], q[2]], [q[0], q[2], q[3]]], [[q[0], q[1], q[3]], [q[1], q[2], q[3]]]];
    let facing = |s: &[[u32; 3]; 2], dir: DVec3| s.iter().map(|&t| normal(t).dot(dir)).fold(f64::INFINITY, f64::min);
    // None: both diagonals are valid and the field decides.
    let choice: Vec<Option<usize>> = quads
        .iter()
        .map(|&(q, dir)| {
            let s = splits(q);
            let (f0, f1) = (facing(&s[0], dir), facing(&s[1], dir));
            match (f0 > 0.0, f1 > 0.0) {
                (true, false) => Some(0),
                (false, true) => Some(1),
                (true, true) => {
                    let shorter = usize::from(p(q[1]).distance_squared(p(q[3])) < p(q[0]).distance_squared(p(q[2])));
                    // A nearly flat quad (its halves within about 8° of
                    // each other, below the QEF's crease angle) has no
                    // crease to follow: the shorter diagonal, without
                    // evaluating the field.
                    let flat = normal(s[0][0]).normalize_or_zero().dot(normal(s[0][1]).normalize_or_zero()) > FLAT_QUAD;
                    match mode {
                        Mode::Sharp if !flat => None,
                        _ => Some(shorter),
                    }
                }
                (false, false) => Some(usize::from(f1 > f0)),
            }
        })
        .collect();
    // The centres of the four candidate triangles of each undecided quad.
    let centre = |t: [u32; 3]| ((p(t[0]) + p(t[1]) + p(t[2])) / 3.0).as_vec3();
    let centres = quads
        .iter()
        .zip(&choice)
        .filter(|(_, c)| c.is_none())
        .flat_map(|(&(q, _), _)| splits(q).into_iter().flatten().map(centre));
    let mut grads = Vec::new();
    probe.values_and_gradients(program, centres, delta, &mut grads);
    let mut g = grads.chunks_exact(4);
    quads
        .iter()
        .zip(choice)
        .flat_map(|(&(q, _), c)| {
            let s = splits(q);
            let best = c.unwrap_or_else(|| {
                let g = g.next().expect("one gradient per candidate triangle");
                let score = |k: usize| {
                    (0..2)
                        .map(|j| normal(s[k][j]).normalize_or_zero().dot(g[2 * k + j].1.as_dvec3().normalize_or_zero()))
                        .fold(f64::INFINITY, f64::min)
                };
                usize::from(score(1) > score(0))
            });
            s[best]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_inside_corner_is_one_patch() {
        let mut d = [1.0f32; 8];
        d[0] = -1.0;
        let p = patches(&d, 0);
        assert_eq!(p.count, 1);
        assert_eq!(p.of_edge.iter().filter(|&&g| g != NONE).count(), 3);
    }

    #[test]
    fn two_opposite_corners_are_two_patches() {
        let mut d = [1.0f32; 8];
        d[0] = -1.0;
        d[7] = -1.0;
        assert_eq!(patches(&d, 0).count, 2);
    }

    #[test]
    fn ambiguous_face_follows_the_decider() {
        // Face z = 0 has corners 0, 1, 3, 2 in cyclic order; 0 and 3 are
        // inside. Strongly inside corners join them across the face.
        let mut d = [1.0f32; 8];
        (d[0], d[3], d[1], d[2]) = (-1.0, -1.0, 0.1, 0.1);
        assert_eq!(patches(&d, 0).count, 1);
        (d[0], d[3], d[1], d[2]) = (-0.1, -0.1, 1.0, 1.0);
        assert_eq!(patches(&d, 0).count, 2);
    }
}
