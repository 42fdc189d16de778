//! Triangle meshes as signed distance fields.
//!
//! [`load_mesh`] reads `.obj` (tobj) and `.stl` (stl_io, ASCII or binary)
//! into a triangle soup, cleaning it: triangles with a NaN or infinite
//! vertex, an index past the vertex list, (near) zero area, or the same
//! positions as a triangle kept before (a stacked copy, which would make
//! every distance query visit each copy) are dropped and counted in a
//! [`MeshReport`], which the caller shows the user. A mesh with no triangle
//! left is an error. A mesh wound the wrong way round as a whole (inward
//! normals) is flipped, and one whose neighbouring triangles disagree is
//! reported ([`Winding`]). PLY is not read: the maintained PLY
//! crate needs a newer Rust than this workspace's minimum.
//!
//! [`MeshSdf`] is the signed distance: the exact unsigned distance to the
//! triangles through a BVH, with the sign from the generalised winding
//! number, so meshes with small holes still have a correct inside.
//!
//! # Meshes in scenes: bake at load
//! Scenes should bake a mesh to a grid once ([`mesh_to_grid`]) and render
//! the grid, not evaluate [`MeshSdf`] per step. Measured with
//! `cargo run --release -p spheretrace-field --example mesh_strategy`
//! (160×160 depth images, 2 shared cores; depth error of the grid render
//! against the direct one, relative to the object's size of 2):
//!
//! | mesh | triangles | direct render | grid 32³ bake + render, p99 err | 64³ | 128³ |
//! |---|---|---|---|---|---|
//! | icosphere | 20 480 | 2.2 s | 0.34 + 0.07 s, 5.2e-3 | 2.6 + 0.09 s, 1.4e-3 | 18 + 0.15 s, 3.7e-4 |
//! | icosphere | 81 920 | 6.7 s | 0.67 + 0.07 s, 5.1e-3 | 4.8 + 0.08 s, 1.3e-3 | 35 + 0.09 s, 2.9e-4 |
//! | torus | 65 536 | 5.8 s | 0.16 + 0.08 s, 1.3e-2 | 1.1 + 0.13 s, 3.1e-3 | 8.4 + 0.10 s, 8.7e-4 |
//! | box | 3 072 | 3.2 s | 0.07 + 0.11 s, 1.4e-2 | 0.58 + 0.12 s, 8.6e-3 | 3.7 + 0.11 s, 1.1e-3 |
//!
//! A mesh evaluation costs 6–18 µs (nearest triangle plus winding number),
//! a grid evaluation 0.1–0.3 µs, so a grid render is 20–70× faster. At
//! equal quality (depth error below the pixel footprint, about 8e-3 of the
//! size here, reached at 64³ on smooth meshes; the error falls 4× per
//! doubling) bake plus render already wins at this tiny image size for
//! most meshes, and the bake is paid once for every frame, light and
//! pixel after it: a 1920×1080 frame evaluates about 80 times more points
//! than these images. Sharp edges are rounded by about a cell, so boxes
//! need a finer grid (silhouette pixels differ at 64³).

mod bvh;
mod orient;
mod sdf;

use std::collections::{HashMap, HashSet};
use std::fmt;
use std::path::Path;

use glam::Vec3;
use spheretrace_core::Aabb;

pub use orient::Winding;
pub use sdf::{mesh_to_grid, MeshSdf};

use crate::error::{io, FieldError, Result};

/// A triangle soup (counter-clockwise seen from outside for a correct sign).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub triangles: Vec<[Vec3; 3]>,
}

/// What loading and cleaning a mesh found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MeshReport {
    /// Triangles in the file (after triangulating polygons).
    pub read: usize,
    /// Triangles kept.
    pub kept: usize,
    /// Dropped for a NaN or infinite coordinate.
    pub non_finite: usize,
    /// Dropped for (near) zero area: repeated vertices, or collinear.
    pub degenerate: usize,
    /// Dropped for a vertex index past the vertex list.
    pub bad_index: usize,
    /// Dropped as a copy of a triangle kept before it (the same three
    /// vertex positions in the same cyclic order). Stacked copies add
    /// nothing to the surface but make every distance query visit each.
    pub duplicate: usize,
    /// Edges of kept triangles used by only one triangle: holes in the
    /// surface (0 for a closed mesh). Informational: the winding-number
    /// sign tolerates small holes.
    pub open_edges: usize,
    /// How the triangles were wound; a reversed mesh has been flipped.
    pub winding: Winding,
}

impl MeshReport {
    /// True when nothing was dropped.
    pub fn is_clean(&self) -> bool {
        self.non_finite == 0 && self.degenerate == 0 && self.bad_index == 0 && self.duplicate == 0
    }

    /// Triangles dropped in all.
    pub fn dropped(&self) -> usize {
        self.non_finite + self.degenerate + self.bad_index + self.duplicate
    }

    /// What a user should be told about the mesh, in a few words (`None`
    /// for a clean, closed, outward mesh); [`MeshReport`]'s `Display` says
    /// the rest.
    pub fn notice(&self) -> Option<&'static str> {
        if !self.is_clean() {
            Some("was cleaned")
        } else if let Winding::Mixed { .. } = self.winding {
            Some("has mixed winding")
        } else if self.winding == Winding::Reversed {
            Some("was wound inside out")
        } else if self.open_edges > 0 {
            Some("is not watertight")
        } else {
            None
        }
    }
}

impl fmt::Display for MeshReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} of {} triangles kept", self.kept, self.read)?;
        let mut parts = Vec::new();
        if self.non_finite > 0 {
            parts.push(format!("{} with NaN or infinite coordinates", self.non_finite));
        }
        if self.degenerate > 0 {
            parts.push(format!("{} degenerate (zero area)", self.degenerate));
        }
        if self.bad_index > 0 {
            parts.push(format!("{} with a vertex index out of range", self.bad_index));
        }
        if self.duplicate > 0 {
            parts.push(format!("{} duplicates", self.duplicate));
        }
        if !parts.is_empty() {
            write!(f, "; dropped {}", parts.join(", "))?;
        }
        if self.open_edges > 0 {
            write!(f, "; {} open edges (not watertight)", self.open_edges)?;
        }
        match self.winding {
            Winding::Outward => {}
            Winding::Reversed => {
                write!(f, "; reversed winding (inward normals, no inside): every triangle flipped")?
            }
            Winding::Mixed { edges } => write!(
                f,
                "; mixed winding: {edges} edges join triangles wound opposite ways, so the inside may be wrong (make the normals consistent in a mesh editor)"
            )?,
        }
        Ok(())
    }
}

impl Mesh {
    /// Builds a cleaned, outward-wound mesh from indexed triangles,
    /// reporting what was dropped or flipped (see the module docs).
    pub fn from_indexed(vertices: &[Vec3], triangles: &[[usize; 3]]) -> (Mesh, MeshReport) {
        let mut report = MeshReport { read: triangles.len(), ..MeshReport::default() };
        let mut out = Vec::with_capacity(triangles.len());
        let mut kept = Vec::with_capacity(triangles.len());
        let mut edges: HashMap<(usize, usize), u32> = HashMap::new();
        let mut seen: HashSet<[[u32; 3]; 3]> = HashSet::with_capacity(triangles.len());
        for t in triangles {
            if t.iter().any(|&i| i >= vertices.len()) {
                report.bad_index += 1;
                continue;
            }
            let v = t.map(|i| vertices[i]);
            if !v.iter().all(|p| p.is_finite()) {
                report.non_finite += 1;
                continue;
            }
            if is_degenerate(&v) || t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                report.degenerate += 1;
                continue;
            }
            if !seen.insert(canonical(&v)) {
                report.duplicate += 1;
                continue;
            }
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                *edges.entry((a.min(b), a.max(b))).or_default() += 1;
            }
            out.push(v);
            kept.push(*t);
        }
        report.kept = out.len();
        report.open_edges = edges.values().filter(|&&n| n == 1).count();
        report.winding = orient::orient(&mut out, &kept);
        (Mesh { triangles: out }, report)
    }

    /// The bounding box of the triangles.
    pub fn bounds(&self) -> Aabb {
        self.triangles.iter().flatten().fold(Aabb::EMPTY, |b, p| Aabb::new(b.min.min(*p), b.max.max(*p)))
    }
}

/// A triangle's vertex positions as bits, rotated to start at the smallest
/// vertex: the same for every cyclic order of one triangle, different for
/// the reversed one (which faces the other way).
fn canonical(v: &[Vec3; 3]) -> [[u32; 3]; 3] {
    // +0.0 and -0.0 are one position.
    let bits = v.map(|p| (p + Vec3::ZERO).to_array().map(f32::to_bits));
    let first = (0..3).min_by_key(|&i| bits[i]).unwrap_or(0);
    [bits[first], bits[(first + 1) % 3], bits[(first + 2) % 3]]
}

/// A triangle whose area is negligible against its longest edge (f32
/// precision): its normal and solid angle are noise.
fn is_degenerate(v: &[Vec3; 3]) -> bool {
    let e0 = v[1] - v[0];
    let e1 = v[2] - v[0];
    let e2 = v[2] - v[1];
    let longest2 = e0.length_squared().max(e1.length_squared()).max(e2.length_squared());
    let cross = e0.cross(e1).length();
    // NaN-safe: a NaN area counts as degenerate.
    cross.is_nan() || cross <= 1e-6 * longest2
}

/// The largest mesh file read, in bytes.
pub const MAX_MESH_FILE_BYTES: u64 = 1 << 30;

/// Reads a `.obj`, `.stl` or `.ply` mesh (by extension, case-insensitively)
/// and cleans it. The file must be a regular file of at most
/// [`MAX_MESH_FILE_BYTES`] (read through [`spheretrace_files::input`]); an
/// OBJ's material libraries (`mtllib`) are never opened, since only the
/// geometry is used and a material file could name any file. Errors when
/// the file cannot be read or parsed, or when no triangle survives
/// cleaning; otherwise the report says what was dropped.
pub fn load_mesh(path: &Path) -> Result<(Mesh, MeshReport)> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let read = |path: &Path| spheretrace_files::input::read(path, MAX_MESH_FILE_BYTES).map_err(io(path));
    let (vertices, faces) = match ext.as_deref() {
        Some("obj") => read_obj(path, &read(path)?)?,
        Some("stl") => read_stl(path, &read(path)?)?,
        Some("ply") => read_ply(path, &read(path)?)?,
        _ => return Err(FieldError::MeshFormat { path: path.to_path_buf() }),
    };
    let (mesh, report) = Mesh::from_indexed(&vertices, &faces);
    if mesh.triangles.is_empty() {
        return Err(FieldError::NoTriangles { path: path.to_path_buf(), report });
    }
    Ok((mesh, report))
}

fn read_obj(path: &Path, bytes: &[u8]) -> Result<(Vec<Vec3>, Vec<[usize; 3]>)> {
    // Positions are indexed directly (no single_index), so shared vertices
    // stay shared and open edges can be counted.
    let options = tobj::LoadOptions { triangulate: true, single_index: false, ignore_points: true, ignore_lines: true };
    // Materials are not loaded: the loader refuses every `mtllib` without
    // touching the file system, and tobj keeps the geometry.
    let no_materials = |_: &Path| Err(tobj::LoadError::OpenFileFailed);
    let (models, _materials) =
        tobj::load_obj_buf(&mut std::io::Cursor::new(bytes), &options, no_materials).map_err(|e| {
            let text = String::from_utf8_lossy(bytes);
            let reason = match obj_error_line(&text, &e) {
                Some((n, line)) => format!("line {n}: OBJ: {e}: `{}`", line.chars().take(60).collect::<String>()),
                None => format!("OBJ: {e}"),
            };
            FieldError::MeshParse { path: path.to_path_buf(), reason }
        })?;
    let mut vertices = Vec::new();
    let mut faces = Vec::new();
    for m in &models {
        let base = vertices.len();
        let p = &m.mesh.positions;
        vertices.extend(p.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])));
        faces.extend(
            m.mesh.indices.chunks_exact(3).map(|t| [base + t[0] as usize, base + t[1] as usize, base + t[2] as usize]),
        );
    }
    Ok((vertices, faces))
}

/// The first line (1-based, with its text) that has the problem `err`
/// names: tobj reports what went wrong but not where.
fn obj_error_line<'a>(text: &'a str, err: &tobj::LoadError) -> Option<(usize, &'a str)> {
    use tobj::LoadError as E;
    let floats = |rest: &[&str], n: usize| rest.len() >= n && rest[..n].iter().all(|t| t.parse::<f32>().is_ok());
    let positions = text.lines().filter(|l| l.split_whitespace().next() == Some("v")).count() as i64;
    let index_ok = |t: &str| {
        let v = t.split('/').next().unwrap_or("");
        v.parse::<i64>().is_ok_and(|i| i != 0 && i <= positions && -i <= positions)
    };
    text.lines().enumerate().find_map(|(i, line)| {
        let mut words = line.split_whitespace();
        let key = words.next()?;
        let rest: Vec<&str> = words.collect();
        let bad = match (err, key) {
            (E::PositionParseError, "v") => !floats(&rest, 3),
            (E::NormalParseError, "vn") => !floats(&rest, 3),
            (E::TexcoordParseError, "vt") => !floats(&rest, 1),
            (E::FaceParseError | E::InvalidPolygon, "f") => {
                rest.len() < 3 || rest.iter().any(|t| t.split('/').next().unwrap_or("").parse::<i64>().is_err())
            }
            (E::FaceVertexOutOfBounds, "f") => !rest.iter().all(|t| index_ok(t)),
            _ => false,
        };
        bad.then_some((i + 1, line.trim()))
    })
}

/// Reads a PLY file (ASCII or binary) with `ply-rs-bw`: the `vertex`
/// element's `x`, `y`, `z` and the `face` element's `vertex_indices` (or
/// `vertex_index`) lists, fan-triangulated. The parser caps its
/// preallocation, so a header promising huge counts cannot exhaust memory.
fn read_ply(path: &Path, bytes: &[u8]) -> Result<(Vec<Vec3>, Vec<[usize; 3]>)> {
    use ply_rs_bw::parser::Parser;
    use ply_rs_bw::ply::{DefaultElement, Property};
    let bad = |reason: String| FieldError::MeshParse { path: path.to_path_buf(), reason };
    let mut reader = std::io::Cursor::new(bytes);
    let ply = Parser::<DefaultElement>::new().read_ply(&mut reader).map_err(|e| bad(format!("PLY: {e}")))?;
    let verts = ply.payload.get("vertex").ok_or_else(|| bad("PLY: no `vertex` element".into()))?;
    let mut vertices = Vec::with_capacity(verts.len());
    for (i, v) in verts.iter().enumerate() {
        let coord = |k: &str| {
            v.get(k)
                .and_then(Property::to_f32_lossy)
                .ok_or_else(|| bad(format!("PLY: vertex {i} has no numeric `{k}`")))
        };
        vertices.push(Vec3::new(coord("x")?, coord("y")?, coord("z")?));
    }
    let mut faces = Vec::new();
    if let Some(list) = ply.payload.get("face") {
        for (i, f) in list.iter().enumerate() {
            let list = f
                .get("vertex_indices")
                .or_else(|| f.get("vertex_index"))
                .ok_or_else(|| bad(format!("PLY: face {i} has no `vertex_indices` list")))?;
            let idx = list.to_u32_list().ok_or_else(|| bad(ply_index_problem(i, list)))?;
            for k in 1..idx.len().saturating_sub(1) {
                faces.push([idx[0] as usize, idx[k] as usize, idx[k + 1] as usize]);
            }
        }
    }
    Ok((vertices, faces))
}

/// Why a face's index list is not a list of vertex numbers: a negative
/// index, or a list of floats or a scalar.
fn ply_index_problem(face: usize, list: &ply_rs_bw::ply::Property) -> String {
    use ply_rs_bw::ply::Property;
    let negative = match list {
        Property::ListChar(v) => v.iter().map(|&x| x as i64).find(|&x| x < 0),
        Property::ListShort(v) => v.iter().map(|&x| x as i64).find(|&x| x < 0),
        Property::ListInt(v) => v.iter().map(|&x| x as i64).find(|&x| x < 0),
        _ => None,
    };
    match negative {
        Some(x) => format!("PLY: face {face} has a negative vertex index ({x})"),
        None => format!("PLY: face {face}'s `vertex_indices` is not a list of integers"),
    }
}

fn read_stl(path: &Path, bytes: &[u8]) -> Result<(Vec<Vec3>, Vec<[usize; 3]>)> {
    let len = bytes.len() as u64;
    let head = &bytes[..bytes.len().min(84)];
    let ascii = head[..head.len().min(5)].eq_ignore_ascii_case(b"solid");
    // A binary file's size is fixed by its triangle count; check it here
    // for a clear error (an ASCII file may also start with "solid").
    if !ascii {
        if len < 84 {
            return Err(FieldError::Truncated {
                path: path.to_path_buf(),
                what: "shorter than a binary STL header".into(),
            });
        }
        let count = u32::from_le_bytes([head[80], head[81], head[82], head[83]]) as u64;
        if len != 84 + 50 * count {
            return Err(FieldError::Truncated {
                path: path.to_path_buf(),
                what: format!(
                    "binary STL header promises {count} triangles ({} bytes) but the file has {len}",
                    84 + 50 * count
                ),
            });
        }
    }
    let mut reader = std::io::Cursor::new(bytes);
    let mesh = stl_io::read_stl(&mut reader)
        .map_err(|e| FieldError::MeshParse { path: path.to_path_buf(), reason: format!("STL: {e}") })?;
    let vertices = mesh.vertices.iter().map(|v| Vec3::from_array(v.0)).collect();
    let faces = mesh.faces.iter().map(|f| f.vertices).collect();
    Ok((vertices, faces))
}

/// An icosphere of radius 1: the icosahedron subdivided `levels` times,
/// vertices pushed onto the sphere, triangles counter-clockwise from outside
/// (`20·4^levels` triangles). A reference mesh of the unit sphere, for tests
/// and examples of the mesh pipeline.
pub fn icosphere(levels: u32) -> (Vec<Vec3>, Vec<[usize; 3]>) {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut v: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut f: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid: HashMap<(usize, usize), usize> = HashMap::new();
        let mut m = |a: usize, b: usize, v: &mut Vec<Vec3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push(((v[a] + v[b]) * 0.5).normalize());
                v.len() - 1
            })
        };
        let mut g = Vec::with_capacity(f.len() * 4);
        for [a, b, c] in f {
            let (ab, bc, ca) = (m(a, b, &mut v), m(b, c, &mut v), m(c, a, &mut v));
            g.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = g;
    }
    (v, f)
}
