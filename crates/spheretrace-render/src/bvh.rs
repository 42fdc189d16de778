//! A bounding-volume hierarchy over the children of the root union, so
//! that a ray segment, a tile of rays or a point finds the few objects
//! that matter to it in `O(log n)` box tests instead of `n`.
//!
//! Built once per render by median splits on the longest axis of the
//! children's box centres, [`LEAF_SIZE`] children at most per leaf.
//! Children with unbounded boxes (ground planes) are kept aside in
//! [`Bvh::unbounded`]: every query sees them.

use glam::Vec3A;

/// Most children per leaf.
pub const LEAF_SIZE: usize = 4;

/// A node: its box and either two children (`count == 0`; the left one
/// follows it, `index` is the right one) or a leaf (`count` items from
/// `items[index..]`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Node {
    pub min: Vec3A,
    pub max: Vec3A,
    pub index: u32,
    pub count: u32,
}

impl Node {
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }
}

#[derive(Clone, Debug, Default)]
pub(crate) struct Bvh {
    pub nodes: Vec<Node>,
    /// Child indices in leaf order.
    pub items: Vec<u32>,
    /// Children whose boxes are not finite, outside the tree.
    pub unbounded: Vec<u32>,
}

impl Bvh {
    /// Builds the hierarchy over `boxes` (`(min, max)` of each child).
    pub fn build(boxes: &[(Vec3A, Vec3A)]) -> Bvh {
        let mut bvh = Bvh::default();
        let mut items = Vec::new();
        for (i, (min, max)) in boxes.iter().enumerate() {
            if min.is_finite() && max.is_finite() {
                items.push(i as u32);
            } else {
                bvh.unbounded.push(i as u32);
            }
        }
        if !items.is_empty() {
            bvh.split(boxes, &mut items, 0);
        }
        bvh.items = items;
        bvh
    }

    /// Appends the node for `items`, a window of the final item order
    /// starting at `offset`, and its subtree; returns the node's index.
    fn split(&mut self, boxes: &[(Vec3A, Vec3A)], items: &mut [u32], offset: u32) -> u32 {
        let (mut min, mut max) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
        let (mut cmin, mut cmax) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
        for &i in items.iter() {
            let (a, b) = boxes[i as usize];
            min = min.min(a);
            max = max.max(b);
            let c = 0.5 * (a + b);
            cmin = cmin.min(c);
            cmax = cmax.max(c);
        }
        let me = self.nodes.len() as u32;
        self.nodes.push(Node { min, max, index: offset, count: items.len() as u32 });
        if items.len() <= LEAF_SIZE {
            return me;
        }
        let extent = cmax - cmin;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = items.len() / 2;
        let centre = |i: &u32| {
            let (a, b) = boxes[*i as usize];
            a[axis] + b[axis]
        };
        items.select_nth_unstable_by(mid, |a, b| centre(a).total_cmp(&centre(b)));
        let (left, right) = items.split_at_mut(mid);
        self.split(boxes, left, offset);
        let r = self.split(boxes, right, offset + mid as u32);
        self.nodes[me as usize].index = r;
        self.nodes[me as usize].count = 0;
        me
    }

    /// Appends to `out` every bounded child whose node boxes and own box
    /// pass `test` (a conservative overlap test of a box), in tree order.
    pub fn collect(&self, boxes: &[(Vec3A, Vec3A)], test: impl Fn(Vec3A, Vec3A) -> bool, out: &mut Vec<u32>) {
        self.collect_by(
            &test,
            |i| {
                let (a, b) = boxes[i as usize];
                test(a, b)
            },
            out,
        );
    }

    /// [`Bvh::collect`] with a test of its own for the items: `node(min,
    /// max)` prunes the hierarchy, and `item(i)` decides each item of the
    /// leaves reached.
    pub fn collect_by(&self, node: impl Fn(Vec3A, Vec3A) -> bool, item: impl Fn(u32) -> bool, out: &mut Vec<u32>) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let n = self.nodes[stack[top] as usize];
            if !node(n.min, n.max) {
                continue;
            }
            if n.is_leaf() {
                out.extend(self.items[n.index as usize..(n.index + n.count) as usize].iter().filter(|&&i| item(i)));
            } else {
                let left = stack[top] + 1;
                stack[top] = n.index;
                stack[top + 1] = left;
                top += 2;
            }
        }
    }

    /// The nearest-first point query: calls `eval(child)` for each child
    /// that can still lower `best`, the value of the closest object so far,
    /// and returns `(best, winner)`. A child (or node) is skipped when its
    /// box is at least `best` away, or when `best <= 0` (the point is
    /// inside an object: any value at most 0 is a safe bound); `best`
    /// starts from the unbounded children, which are always evaluated.
    pub fn nearest(&self, boxes: &[(Vec3A, Vec3A)], q: Vec3A, mut eval: impl FnMut(u32) -> f32) -> (f32, u32) {
        let (mut best, mut winner) = (f32::INFINITY, u32::MAX);
        for &i in &self.unbounded {
            let d = eval(i);
            if d < best || winner == u32::MAX {
                (best, winner) = (d, i);
            }
        }
        if self.nodes.is_empty() {
            return (best, winner);
        }
        let d2 = |min: Vec3A, max: Vec3A| (min - q).max(q - max).max(Vec3A::ZERO).length_squared();
        let mut stack = [(0u32, 0.0f32); 64];
        stack[0] = (0, d2(self.nodes[0].min, self.nodes[0].max));
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (ni, nd) = stack[top];
            let skip = |d: f32, best: f32, winner: u32| winner != u32::MAX && (best <= 0.0 || d >= best * best);
            if skip(nd, best, winner) {
                continue;
            }
            let n = self.nodes[ni as usize];
            if n.is_leaf() {
                for &i in &self.items[n.index as usize..(n.index + n.count) as usize] {
                    let (a, b) = boxes[i as usize];
                    if skip(d2(a, b), best, winner) {
                        continue;
                    }
                    let d = eval(i);
                    if d < best || winner == u32::MAX {
                        (best, winner) = (d, i);
                    }
                }
            } else {
                // Push the farther child first so the nearer one runs next.
                let (l, r) = (ni + 1, n.index);
                let (ln, rn) = (self.nodes[l as usize], self.nodes[r as usize]);
                let (dl, dr) = (d2(ln.min, ln.max), d2(rn.min, rn.max));
                let (near, far) = if dl <= dr { ((l, dl), (r, dr)) } else { ((r, dr), (l, dl)) };
                stack[top] = far;
                stack[top + 1] = near;
                top += 2;
            }
        }
        (best, winner)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn boxes(n: usize) -> Vec<(Vec3A, Vec3A)> {
        (0..n)
            .map(|i| {
                let c = Vec3A::new((i % 17) as f32, ((i / 17) % 13) as f32, (i / 221) as f32 * 0.5);
                (c - Vec3A::splat(0.2), c + Vec3A::splat(0.3))
            })
            .collect()
    }

    #[test]
    fn collect_finds_exactly_the_overlapping_boxes() {
        let b = boxes(1000);
        let bvh = Bvh::build(&b);
        let (lo, hi) = (Vec3A::new(3.1, 2.0, 0.0), Vec3A::new(7.9, 5.5, 1.2));
        let test = |a: Vec3A, c: Vec3A| a.cmple(hi).all() && c.cmpge(lo).all();
        let mut got = Vec::new();
        bvh.collect(&b, test, &mut got);
        got.sort();
        let want: Vec<u32> = (0..1000).filter(|&i| test(b[i as usize].0, b[i as usize].1)).collect();
        assert_eq!(got, want);
        assert!(!want.is_empty());
    }

    #[test]
    fn nearest_matches_brute_force() {
        let b = boxes(700);
        let bvh = Bvh::build(&b);
        // Distance to each box centre's sphere of radius 0.2: an exact
        // field whose box is the child's box.
        let field = |i: u32, q: Vec3A| (q - 0.5 * (b[i as usize].0 + b[i as usize].1)).length() - 0.2;
        for k in 0..200 {
            let q = Vec3A::new((k * 7 % 19) as f32 * 0.9, (k * 3 % 14) as f32 * 1.1, (k % 5) as f32 * 0.4);
            let (best, _) = bvh.nearest(&b, q, |i| field(i, q));
            let brute = (0..700).map(|i| field(i, q)).fold(f32::INFINITY, f32::min);
            if brute > 0.0 {
                assert_eq!(best, brute, "at {q}");
            } else {
                assert!(best <= 0.0 && best >= brute, "at {q}: {best} vs {brute}");
            }
        }
    }
}
