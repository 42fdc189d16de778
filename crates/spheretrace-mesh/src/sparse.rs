//! Finding the surface cells: an octree over blocks of cells pruned by
//! interval bounds, dense SIMD sampling of the blocks that remain, and a
//! closure step that makes the set of cells complete around every
//! sign-changing edge.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::atomic::{AtomicUsize, Ordering};

use glam::Vec3;
use rayon::prelude::*;
use spheretrace_core::{Evaluator, Program, Shape};

/// Cells per side of a block: the octree stops at blocks, which are sampled
/// densely. Interval bounds over single cells cost more than the 8 samples
/// they would save, and an 8³ block is 729 samples, 92 SIMD chunks.
pub const BLOCK: u32 = 8;

/// The finest grid: `cells` cubes of side `h` from `min`. Sample `i` (a
/// cell corner) lies at `min + i·h`, always computed the same way, so that a
/// corner shared by cells of different blocks gets the same value.
#[derive(Clone, Copy, Debug)]
pub struct Lattice {
    pub min: Vec3,
    pub h: f32,
    pub cells: [u32; 3],
}

impl Lattice {
    /// The position of sample (corner) `i`.
    #[inline]
    pub fn point(&self, i: [u32; 3]) -> Vec3 {
        Vec3::new(
            self.min.x + i[0] as f32 * self.h,
            self.min.y + i[1] as f32 * self.h,
            self.min.z + i[2] as f32 * self.h,
        )
    }

    pub fn contains_cell(&self, c: [i64; 3]) -> bool {
        (0..3).all(|a| c[a] >= 0 && c[a] < self.cells[a] as i64)
    }
}

/// A cell's key: its index packed into 21 bits per axis, ordered z, y, x
/// (so sorting keys sorts cells in z-major order).
#[inline]
pub fn key(c: [u32; 3]) -> u64 {
    (c[2] as u64) << 42 | (c[1] as u64) << 21 | c[0] as u64
}

/// Hashes cell keys ([`key`]) with the splitmix64 finaliser: two
/// multiplications instead of SipHash's rounds, with every bit of the key
/// reaching the low bits that pick a bucket. Keys come from the lattice,
/// not from an adversary.
#[derive(Clone, Copy, Default)]
pub struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(self.0 ^ b as u64);
        }
    }

    fn write_u64(&mut self, x: u64) {
        let mut z = x ^ self.0.rotate_left(5);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        self.0 = z ^ (z >> 31);
    }
}

/// A map from cell keys ([`key`]).
pub type KeyMap<V> = HashMap<u64, V, BuildHasherDefault<KeyHasher>>;

/// The largest cell count along an axis that [`key`] can hold.
pub const MAX_CELLS: u32 = 1 << 21;

/// The offset of corner `c` of a cell (bit 0: x, bit 1: y, bit 2: z).
#[inline]
pub fn corner_offset(c: usize) -> [u32; 3] {
    [(c & 1) as u32, (c >> 1 & 1) as u32, (c >> 2 & 1) as u32]
}

/// The 12 edges of a cell: edge `axis·4 + bu + 2·bv` runs along `axis`
/// from the corner whose bits along `u = axis+1` and `v = axis+2` (mod 3)
/// are `bu` and `bv`.
pub fn edge_corners(e: usize) -> (usize, usize) {
    let (axis, bu, bv) = (e / 4, e & 1, e >> 1 & 1);
    let start = bu << ((axis + 1) % 3) | bv << ((axis + 2) % 3);
    (start, start | 1 << axis)
}

/// The edge between two corners that differ in one bit.
pub fn edge_between(a: usize, b: usize) -> usize {
    let axis = (a ^ b).trailing_zeros() as usize;
    let start = a.min(b);
    axis * 4 + (start >> ((axis + 1) % 3) & 1) + 2 * (start >> ((axis + 2) % 3) & 1)
}

/// Inside is strictly negative; zero counts as outside, everywhere.
#[inline]
pub fn inside(d: f32) -> bool {
    d < 0.0
}

/// A cell on the surface: its index and its corners' values.
#[derive(Clone, Copy, Debug)]
pub struct Cell {
    pub index: [u32; 3],
    pub d: [f32; 8],
}

impl Cell {
    pub fn edge_crosses(&self, e: usize) -> bool {
        let (a, b) = edge_corners(e);
        inside(self.d[a]) != inside(self.d[b])
    }

    fn mixed(d: &[f32; 8]) -> bool {
        let first = inside(d[0]);
        d.iter().any(|&v| inside(v) != first)
    }
}

/// What finding the cells took.
#[derive(Clone, Copy, Debug, Default)]
pub struct Search {
    pub blocks_total: u64,
    pub blocks_sampled: usize,
    pub samples: u64,
    /// Cells added by the closure step (sign changes the block search
    /// missed because an interval bound was a hair too tight).
    pub closure_cells: usize,
}

/// The surface cells of `shape` on `lattice`, sorted by [`key`].
/// `program` is `shape` compiled. Calls `progress(done, total)` per block.
pub fn surface_cells(
    shape: &Shape,
    program: &Program,
    lattice: &Lattice,
    progress: &(impl Fn(usize, usize) + Sync),
) -> (Vec<Cell>, Search) {
    let blocks = surface_blocks(shape, lattice);
    let total = blocks.len();
    let done = AtomicUsize::new(0);
    let every = total.div_ceil(200).max(1);
    progress(0, total);
    let mut cells: Vec<Cell> = blocks
        .par_iter()
        .map_init(BlockScratch::new, |scratch, &origin| {
            let cells = scratch.sample(program, lattice, origin);
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if d.is_multiple_of(every) || d == total {
                progress(d, total);
            }
            cells
        })
        .flatten_iter()
        .collect();
    cells.par_sort_unstable_by_key(|c| key(c.index));
    let blocks_total = lattice.cells.iter().map(|&n| n.div_ceil(BLOCK) as u64).product();
    let samples = blocks.iter().map(|&o| block_extent(lattice, o).iter().map(|&e| e as u64 + 1).product::<u64>()).sum();
    let closure_cells = close(program, lattice, &mut cells);
    (cells, Search { blocks_total, blocks_sampled: total, samples, closure_cells })
}

/// Cells of the block at `origin` along each axis (fewer at the far side).
fn block_extent(lattice: &Lattice, origin: [u32; 3]) -> [u32; 3] {
    [0, 1, 2].map(|a| BLOCK.min(lattice.cells[a] - origin[a]))
}

/// The origins of the blocks that the interval bounds cannot prove free of
/// surface, in a fixed order: an octree whose leaves are blocks, refined
/// breadth first, each level in parallel.
fn surface_blocks(shape: &Shape, lattice: &Lattice) -> Vec<[u32; 3]> {
    let longest = *lattice.cells.iter().max().unwrap_or(&1);
    let mut size = BLOCK;
    while size < longest {
        size *= 2;
    }
    // Rounding can put an interval end off by an ulp; the closure step
    // repairs a missed sign change next to found cells, and this slack keeps
    // such repairs rare.
    let slack = 1e-3 * lattice.h;
    let may_cross = |origin: [u32; 3], size: u32| {
        let far = [0, 1, 2].map(|a| (origin[a] + size).min(lattice.cells[a]));
        let (lo, hi) = shape.interval(lattice.point(origin), lattice.point(far));
        lo <= slack && hi >= -slack
    };
    let mut nodes = if may_cross([0; 3], size) { vec![[0u32; 3]] } else { Vec::new() };
    while size > BLOCK {
        let half = size / 2;
        nodes = nodes
            .par_iter()
            .flat_map_iter(|&o| {
                (0..8)
                    .map(move |c| {
                        let off = corner_offset(c);
                        [0, 1, 2].map(|a| o[a] + off[a] * half)
                    })
                    .filter(|child| (0..3).all(|a| child[a] < lattice.cells[a]))
                    .filter(move |&child| may_cross(child, half))
                    .collect::<Vec<_>>()
            })
            .collect();
        size = half;
    }
    nodes
}

/// One worker's buffers for sampling blocks.
struct BlockScratch {
    eval: Evaluator,
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    d: Vec<f32>,
}

impl BlockScratch {
    fn new() -> BlockScratch {
        BlockScratch { eval: Evaluator::new(), x: Vec::new(), y: Vec::new(), z: Vec::new(), d: Vec::new() }
    }

    /// Samples every corner of the block at `origin` in one batch and
    /// returns its cells with a sign change, in z-major order.
    fn sample(&mut self, program: &Program, lattice: &Lattice, origin: [u32; 3]) -> Vec<Cell> {
        let e = block_extent(lattice, origin);
        let (sx, sy, sz) = (e[0] as usize + 1, e[1] as usize + 1, e[2] as usize + 1);
        let n = sx * sy * sz;
        for buf in [&mut self.x, &mut self.y, &mut self.z, &mut self.d] {
            buf.clear();
            buf.resize(n, 0.0);
        }
        let mut at = 0;
        for k in 0..sz as u32 {
            for j in 0..sy as u32 {
                for i in 0..sx as u32 {
                    let p = lattice.point([origin[0] + i, origin[1] + j, origin[2] + k]);
                    (self.x[at], self.y[at], self.z[at]) = (p.x, p.y, p.z);
                    at += 1;
                }
            }
        }
        self.eval.eval_batch(program, &self.x, &self.y, &self.z, &mut self.d);
        let mut cells = Vec::new();
        let idx = |i: usize, j: usize, k: usize| (k * sy + j) * sx + i;
        for k in 0..e[2] as usize {
            for j in 0..e[1] as usize {
                for i in 0..e[0] as usize {
                    let d = std::array::from_fn(|c| {
                        let o = corner_offset(c);
                        self.d[idx(i + o[0] as usize, j + o[1] as usize, k + o[2] as usize)]
                    });
                    if Cell::mixed(&d) {
                        let index = [origin[0] + i as u32, origin[1] + j as u32, origin[2] + k as u32];
                        cells.push(Cell { index, d });
                    }
                }
            }
        }
        cells
    }
}

/// The 4 cells around edge `e` of `cell` (the cell itself included), as
/// signed indices (they may lie outside the lattice).
pub fn cells_around(cell: [u32; 3], e: usize) -> [[i64; 3]; 4] {
    let (axis, bu, bv) = (e / 4, e & 1, e >> 1 & 1);
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let du = if bu == 1 { 1 } else { -1 };
    let dv = if bv == 1 { 1 } else { -1 };
    let c = cell.map(|x| x as i64);
    let at = |su: i64, sv: i64| {
        let mut n = c;
        n[u] += su;
        n[v] += sv;
        n
    };
    [at(0, 0), at(du, 0), at(du, dv), at(0, dv)]
}

/// Adds every cell that shares a sign-changing edge with a cell of `cells`
/// but is missing from it, until none is missing, so that every such edge
/// has all four of its cells (the mesh is then closed by construction).
/// Keeps `cells` sorted; returns how many were added.
fn close(program: &Program, lattice: &Lattice, cells: &mut Vec<Cell>) -> usize {
    let mut added = 0;
    loop {
        let known: KeyMap<()> = cells.iter().map(|c| (key(c.index), ())).collect();
        let mut missing: Vec<[u32; 3]> = cells
            .par_iter()
            .flat_map_iter(|cell| {
                let mut out = Vec::new();
                for e in (0..12).filter(|&e| cell.edge_crosses(e)) {
                    for n in cells_around(cell.index, e) {
                        if lattice.contains_cell(n) {
                            let n = n.map(|x| x as u32);
                            if !known.contains_key(&key(n)) {
                                out.push(n);
                            }
                        }
                    }
                }
                out
            })
            .collect();
        missing.sort_unstable_by_key(|&c| key(c));
        missing.dedup();
        if missing.is_empty() {
            return added;
        }
        let new: Vec<Cell> = missing
            .par_iter()
            .map_init(Evaluator::new, |eval, &index| {
                let d = std::array::from_fn(|c| {
                    let o = corner_offset(c);
                    eval.eval_point(program, lattice.point([index[0] + o[0], index[1] + o[1], index[2] + o[2]]))
                });
                Cell { index, d }
            })
            .filter(|c| Cell::mixed(&c.d))
            .collect();
        if new.is_empty() {
            return added;
        }
        added += new.len();
        cells.extend(new);
        cells.par_sort_unstable_by_key(|c| key(c.index));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edge_tables_agree() {
        for e in 0..12 {
            let (a, b) = edge_corners(e);
            assert_eq!((a ^ b).count_ones(), 1);
            assert!(a < b);
            assert_eq!(edge_between(a, b), e);
            assert_eq!(edge_between(b, a), e);
        }
    }

    #[test]
    fn cells_around_an_edge_share_it() {
        let cell = [5, 5, 5];
        for e in 0..12 {
            let (a, b) = edge_corners(e);
            let (pa, pb) = (corner_offset(a), corner_offset(b));
            let ends = |c: [i64; 3]| {
                let g = |o: [u32; 3]| [0, 1, 2].map(|i| cell[i] as i64 + o[i] as i64);
                let (ga, gb) = (g(pa), g(pb));
                // Both ends are corners of c.
                (0..3).all(|i| (ga[i] - c[i] == 0 || ga[i] - c[i] == 1) && (gb[i] - c[i] == 0 || gb[i] - c[i] == 1))
            };
            for n in cells_around(cell, e) {
                assert!(ends(n), "edge {e}: cell {n:?}");
            }
        }
    }
}
