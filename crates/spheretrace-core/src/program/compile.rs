//! Shape tree → straight-line register program, then register reuse.

use std::collections::HashMap;
use std::sync::Arc;

use glam::Affine3A;

use super::{Instr, ProgramData, Reg};
use crate::shape::{Node, Shape};

pub(super) fn compile(shape: &Shape) -> ProgramData {
    let mut c = Compiler { instrs: Vec::new(), points: 1, values: 0, memo: HashMap::new(), maps: HashMap::new() };
    let out = c.value(shape, 0);
    allocate(fuse(c.instrs), out)
}

/// Fuses `PrimAt` into the `Min` that reads it when nothing else does (the
/// members of a union of translated primitives): one instruction and one
/// register fewer per member. Works on the SSA form, where every register
/// is written once.
fn fuse(instrs: Vec<Instr>) -> Vec<Instr> {
    let mut reads: HashMap<Reg, usize> = HashMap::new();
    let mut instrs = instrs;
    for i in instrs.iter_mut() {
        visit(i, &mut |role, r| {
            if role == Role::ReadValue {
                *reads.entry(*r).or_default() += 1;
            }
        });
    }
    let mut out: Vec<Instr> = Vec::with_capacity(instrs.len());
    for i in instrs {
        if let Instr::Min { dst, a, b } = i {
            if let Some(Instr::PrimAt { dst: v, p, offset, prim }) = out.last() {
                let v = *v;
                // `Min` is `b < a ? b : a`: fuse only as its `b`, so that ties
                // and NaNs resolve as before.
                if b == v && a != v && reads.get(&v) == Some(&1) {
                    let (p, offset, prim) = (*p, *offset, prim.clone());
                    out.pop();
                    out.push(Instr::MinPrimAt { dst, a, p, offset, prim });
                    continue;
                }
            }
        }
        out.push(i);
    }
    out
}

struct Compiler {
    instrs: Vec<Instr>,
    /// SSA counters: every instruction writes a fresh register here; the
    /// allocation pass packs them afterwards.
    points: Reg,
    values: Reg,
    /// (node, point register) → value register: a shared subtree evaluated
    /// at the same point is computed once.
    memo: HashMap<(usize, Reg), Reg>,
    /// (point register, matrix bits) → point register, so one transform
    /// of the same point is applied once.
    maps: HashMap<(Reg, [u32; 12]), Reg>,
}

impl Compiler {
    fn point(&mut self) -> Reg {
        self.points += 1;
        self.points - 1
    }

    fn emit(&mut self, f: impl FnOnce(Reg) -> Instr) -> Reg {
        let dst = self.values;
        self.values += 1;
        self.instrs.push(f(dst));
        dst
    }

    /// `P[p]` mapped by `m`, reusing an earlier identical map.
    fn map(&mut self, src: Reg, m: Affine3A) -> Reg {
        if m == Affine3A::IDENTITY {
            return src;
        }
        let cols = m.to_cols_array();
        let key = (src, cols.map(f32::to_bits));
        if let Some(&r) = self.maps.get(&key) {
            return r;
        }
        let dst = self.point();
        self.instrs.push(Instr::Affine { dst, src, m });
        self.maps.insert(key, dst);
        dst
    }

    /// The value register holding `shape`'s distance at `P[p]`.
    fn value(&mut self, shape: &Shape, p: Reg) -> Reg {
        let key = (Arc::as_ptr(&shape.0) as usize, p);
        if let Some(&r) = self.memo.get(&key) {
            return r;
        }
        let r = self.node(shape, p);
        self.memo.insert(key, r);
        r
    }

    fn node(&mut self, shape: &Shape, p: Reg) -> Reg {
        match shape.node() {
            Node::Primitive(prim) => {
                let prim = prim.clone();
                self.emit(|dst| Instr::Prim { dst, p, prim })
            }
            Node::Union(v) | Node::Intersection(v) => {
                let union = matches!(shape.node(), Node::Union(_));
                let Some((first, rest)) = v.split_first() else {
                    return self.emit(|dst| Instr::Const { dst, v: f32::INFINITY });
                };
                let mut acc = self.value(first, p);
                for s in rest {
                    let b = self.value(s, p);
                    let a = acc;
                    acc = self.emit(|dst| if union { Instr::Min { dst, a, b } } else { Instr::Max { dst, a, b } });
                }
                acc
            }
            Node::Difference(a, b) => {
                let (a, b) = (self.value(a, p), self.value(b, p));
                self.emit(|dst| Instr::Difference { dst, a, b })
            }
            Node::Smooth { op, a, b, k } | Node::Chamfer { op, a, b, k } => {
                let smooth = matches!(shape.node(), Node::Smooth { .. });
                let (a, b, op, k) = (self.value(a, p), self.value(b, p), *op, *k);
                self.emit(
                    |dst| {
                        if smooth {
                            Instr::Smooth { op, dst, a, b, k }
                        } else {
                            Instr::Chamfer { op, dst, a, b, k }
                        }
                    },
                )
            }
            Node::Transform { .. } => {
                // Merge the chain of transforms (and the material tags in
                // between, which do not change distances) into one map.
                // `D'(p) = f·D(M·p)` nested twice is `f1·f2·D(M2·M1·p)`.
                let mut m = Affine3A::IDENTITY;
                let mut factor = 1.0f32;
                let mut s = shape;
                loop {
                    match s.node() {
                        Node::Transform { shape, inverse, factor: f } => {
                            m = *inverse * m;
                            factor *= f;
                            s = shape;
                        }
                        Node::Material { shape, .. } => s = shape,
                        _ => break,
                    }
                }
                // A translated primitive (most objects of a scene) needs no
                // point register: the offset goes with the primitive.
                let a = match s.node() {
                    Node::Primitive(prim) if m.matrix3 == glam::Mat3A::IDENTITY => {
                        let (prim, offset) = (prim.clone(), m.translation.into());
                        self.emit(|dst| Instr::PrimAt { dst, p, offset, prim })
                    }
                    _ => {
                        let q = self.map(p, m);
                        self.value(s, q)
                    }
                };
                if factor == 1.0 {
                    a
                } else {
                    self.emit(|dst| Instr::Scale { dst, a, k: factor })
                }
            }
            Node::Mirror { shape, axes } => {
                let dst = self.point();
                self.instrs.push(Instr::Mirror { dst, src: p, axes: *axes });
                self.value(shape, dst)
            }
            Node::Elongate { shape, h } => {
                let dst = self.point();
                self.instrs.push(Instr::Elongate { dst, src: p, h: *h });
                self.value(shape, dst)
            }
            Node::Round { shape, r } => {
                let (a, k) = (self.value(shape, p), *r);
                self.emit(|dst| Instr::Offset { dst, a, k })
            }
            Node::Onion { shape, t } => {
                let (a, t) = (self.value(shape, p), *t);
                self.emit(|dst| Instr::Shell { dst, a, t })
            }
            Node::Displace { shape, pattern, amplitude, frequency } => {
                let a = self.value(shape, p);
                let (pattern, amplitude, frequency) = (*pattern, *amplitude, *frequency);
                self.emit(|dst| Instr::Displace { dst, a, p, pattern, amplitude, frequency })
            }
            Node::Material { shape, .. } => self.value(shape, p),
            // Loops over candidate cells and sampled grids: the reference
            // evaluator runs the subtree.
            Node::Grid(_)
            | Node::Twist { .. }
            | Node::Bend { .. }
            | Node::Repeat { .. }
            | Node::RepeatLimited { .. }
            | Node::Polar { .. } => {
                let shape = shape.clone();
                self.emit(|dst| Instr::Fallback { dst, p, shape })
            }
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    ReadPoint,
    ReadValue,
    WritePoint,
    WriteValue,
}

/// Calls `f` on every register of `i`: reads first, then the write.
fn visit(i: &mut Instr, f: &mut impl FnMut(Role, &mut Reg)) {
    use Role::*;
    match i {
        Instr::Affine { dst, src, .. } | Instr::Mirror { dst, src, .. } | Instr::Elongate { dst, src, .. } => {
            f(ReadPoint, src);
            f(WritePoint, dst);
        }
        Instr::Prim { dst, p, .. } | Instr::PrimAt { dst, p, .. } | Instr::Fallback { dst, p, .. } => {
            f(ReadPoint, p);
            f(WriteValue, dst);
        }
        Instr::Const { dst, .. } => f(WriteValue, dst),
        Instr::Min { dst, a, b }
        | Instr::Max { dst, a, b }
        | Instr::Difference { dst, a, b }
        | Instr::Smooth { dst, a, b, .. }
        | Instr::Chamfer { dst, a, b, .. } => {
            f(ReadValue, a);
            f(ReadValue, b);
            f(WriteValue, dst);
        }
        Instr::Scale { dst, a, .. } | Instr::Offset { dst, a, .. } | Instr::Shell { dst, a, .. } => {
            f(ReadValue, a);
            f(WriteValue, dst);
        }
        Instr::MinPrimAt { dst, a, p, .. } => {
            f(ReadValue, a);
            f(ReadPoint, p);
            f(WriteValue, dst);
        }
        Instr::Displace { dst, a, p, .. } => {
            f(ReadValue, a);
            f(ReadPoint, p);
            f(WriteValue, dst);
        }
    }
}

/// Packs the SSA registers: a register is free again once its last reader
/// has read it, so an instruction may write a register it reads (every
/// evaluator reads all operands before writing).
fn allocate(mut instrs: Vec<Instr>, output: Reg) -> ProgramData {
    // Last reading instruction of every SSA register.
    let mut last_p: HashMap<Reg, usize> = HashMap::new();
    let mut last_v: HashMap<Reg, usize> = HashMap::new();
    for (n, i) in instrs.iter_mut().enumerate() {
        visit(i, &mut |role, r| match role {
            Role::ReadPoint => {
                last_p.insert(*r, n);
            }
            Role::ReadValue => {
                last_v.insert(*r, n);
            }
            _ => {}
        });
    }
    let mut map_p: HashMap<Reg, Reg> = HashMap::from([(0, 0)]);
    let mut map_v: HashMap<Reg, Reg> = HashMap::new();
    let (mut free_p, mut free_v): (Vec<Reg>, Vec<Reg>) = (Vec::new(), Vec::new());
    let (mut count_p, mut count_v) = (1 as Reg, 0 as Reg);
    for (n, i) in instrs.iter_mut().enumerate() {
        let mut done_p = Vec::new();
        let mut done_v = Vec::new();
        visit(i, &mut |role, r| match role {
            Role::ReadPoint => {
                let ssa = *r;
                *r = map_p[&ssa];
                // The input point is never freed.
                if ssa != 0 && last_p[&ssa] == n && !done_p.contains(r) {
                    done_p.push(*r);
                }
            }
            Role::ReadValue => {
                let ssa = *r;
                *r = map_v[&ssa];
                if ssa != output && last_v[&ssa] == n && !done_v.contains(r) {
                    done_v.push(*r);
                }
            }
            Role::WritePoint => {
                free_p.append(&mut done_p);
                let phys = free_p.pop().unwrap_or_else(|| {
                    count_p += 1;
                    count_p - 1
                });
                map_p.insert(*r, phys);
                *r = phys;
            }
            Role::WriteValue => {
                free_v.append(&mut done_v);
                let phys = free_v.pop().unwrap_or_else(|| {
                    count_v += 1;
                    count_v - 1
                });
                map_v.insert(*r, phys);
                *r = phys;
            }
        });
        // A register written and never read (only the output) stays.
        free_p.append(&mut done_p);
        free_v.append(&mut done_v);
    }
    let output = map_v[&output];
    ProgramData { instrs, point_regs: count_p as usize, value_regs: count_v as usize, output }
}
