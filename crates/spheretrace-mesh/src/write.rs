//! Mesh files: binary STL, OBJ, binary PLY and glTF binary (`.glb`).
//!
//! Every format gets the same vertices and counter-clockwise (outward)
//! triangles. OBJ, PLY and glTF carry the per-vertex normals; where the
//! mesh has colours, PLY and OBJ get them as sRGB (the usual reading of
//! vertex colours there) and glTF as linear `COLOR_0`, as its
//! specification asks. STL has only facet normals (computed from the
//! triangles) and no colours.

use std::io::{self, Write};
use std::path::Path;

use glam::Vec3;

use crate::TriangleMesh;

/// A mesh file format, chosen by the file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Stl,
    Obj,
    Ply,
    Glb,
}

impl Format {
    pub const ALL: [Format; 4] = [Format::Stl, Format::Obj, Format::Ply, Format::Glb];

    /// The extension, lower case, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Stl => "stl",
            Format::Obj => "obj",
            Format::Ply => "ply",
            Format::Glb => "glb",
        }
    }

    /// The format of `path` by its extension (any case).
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Format::ALL.into_iter().find(|f| f.extension() == ext)
    }

    /// Writes `mesh` in this format.
    pub fn write(self, mesh: &TriangleMesh, out: &mut impl Write) -> io::Result<()> {
        match self {
            Format::Stl => write_stl(mesh, out),
            Format::Obj => write_obj(mesh, out),
            Format::Ply => write_ply(mesh, out),
            Format::Glb => write_glb(mesh, out),
        }
    }
}

fn face_normal(mesh: &TriangleMesh, t: &[u32; 3]) -> Vec3 {
    let p = t.map(|i| mesh.positions[i as usize]);
    (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero()
}

/// Binary STL: an 80-byte header, the triangle count, then per triangle
/// its normal, three corners and a zero attribute word.
pub fn write_stl(mesh: &TriangleMesh, out: &mut impl Write) -> io::Result<()> {
    let mut header = [0u8; 80];
    let text = b"spheretrace mesh (binary STL)";
    header[..text.len()].copy_from_slice(text);
    out.write_all(&header)?;
    let count = u32::try_from(mesh.triangles.len())
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "too many triangles for STL"))?;
    out.write_all(&count.to_le_bytes())?;
    for t in &mesh.triangles {
        let mut rec = [0u8; 50];
        let n = face_normal(mesh, t);
        let vs = [n, mesh.positions[t[0] as usize], mesh.positions[t[1] as usize], mesh.positions[t[2] as usize]];
        for (i, v) in vs.iter().enumerate() {
            for (j, x) in v.to_array().iter().enumerate() {
                let at = 12 * i + 4 * j;
                rec[at..at + 4].copy_from_slice(&x.to_le_bytes());
            }
        }
        out.write_all(&rec)?;
    }
    Ok(())
}

/// Linear RGB to sRGB-encoded `0..=1`.
fn to_srgb(c: Vec3) -> Vec3 {
    let f = |x: f32| {
        let x = x.clamp(0.0, 1.0);
        if x <= 0.0031308 {
            12.92 * x
        } else {
            1.055 * x.powf(1.0 / 2.4) - 0.055
        }
    };
    Vec3::new(f(c.x), f(c.y), f(c.z))
}

/// OBJ: `v x y z [r g b]`, `vn`, and `f a//a b//b c//c` (1-based).
pub fn write_obj(mesh: &TriangleMesh, out: &mut impl Write) -> io::Result<()> {
    writeln!(out, "# spheretrace mesh: {} vertices, {} triangles", mesh.positions.len(), mesh.triangles.len())?;
    for (i, p) in mesh.positions.iter().enumerate() {
        match &mesh.colors {
            Some(c) => {
                let c = to_srgb(c[i]);
                writeln!(out, "v {} {} {} {} {} {}", p.x, p.y, p.z, c.x, c.y, c.z)?
            }
            None => writeln!(out, "v {} {} {}", p.x, p.y, p.z)?,
        }
    }
    for n in &mesh.normals {
        writeln!(out, "vn {} {} {}", n.x, n.y, n.z)?;
    }
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| i + 1);
        writeln!(out, "f {a}//{a} {b}//{b} {c}//{c}")?;
    }
    Ok(())
}

/// Binary little-endian PLY: float positions and normals, byte sRGB
/// colours when the mesh has them, `uchar`-counted `uint` face lists.
pub fn write_ply(mesh: &TriangleMesh, out: &mut impl Write) -> io::Result<()> {
    let mut header = String::from("ply\nformat binary_little_endian 1.0\ncomment spheretrace mesh\n");
    header += &format!("element vertex {}\n", mesh.positions.len());
    for p in ["x", "y", "z", "nx", "ny", "nz"] {
        header += &format!("property float {p}\n");
    }
    if mesh.colors.is_some() {
        header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    }
    header += &format!("element face {}\nproperty list uchar uint vertex_indices\nend_header\n", mesh.triangles.len());
    out.write_all(header.as_bytes())?;
    for (i, (p, n)) in mesh.positions.iter().zip(&mesh.normals).enumerate() {
        for x in p.to_array().into_iter().chain(n.to_array()) {
            out.write_all(&x.to_le_bytes())?;
        }
        if let Some(c) = &mesh.colors {
            let c = to_srgb(c[i]);
            out.write_all(&[c.x, c.y, c.z].map(|x| (x * 255.0).round() as u8))?;
        }
    }
    for t in &mesh.triangles {
        out.write_all(&[3])?;
        for i in t {
            out.write_all(&i.to_le_bytes())?;
        }
    }
    Ok(())
}

/// glTF 2.0 binary: a JSON chunk describing one mesh (positions, normals,
/// optional linear `COLOR_0`, `u32` indices) and one buffer chunk. An empty
/// mesh is a scene with no nodes (glTF accessors cannot be empty).
pub fn write_glb(mesh: &TriangleMesh, out: &mut impl Write) -> io::Result<()> {
    use serde_json::json;
    let n = mesh.positions.len();
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut attributes = serde_json::Map::new();
    let mut push_vec3 = |bin: &mut Vec<u8>, data: &[Vec3], name: &str, bounds: bool| {
        let offset = bin.len();
        for v in data {
            for x in v.to_array() {
                bin.extend_from_slice(&x.to_le_bytes());
            }
        }
        views.push(json!({"buffer": 0, "byteOffset": offset, "byteLength": bin.len() - offset, "target": 34962}));
        let mut acc =
            json!({"bufferView": views.len() - 1, "componentType": 5126, "count": data.len(), "type": "VEC3"});
        if bounds {
            let (lo, hi) =
                data.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p)));
            acc["min"] = json!(lo.to_array());
            acc["max"] = json!(hi.to_array());
        }
        accessors.push(acc);
        attributes.insert(name.to_string(), json!(accessors.len() - 1));
    };
    let has_mesh = n > 0 && !mesh.triangles.is_empty();
    let mut doc = json!({
        "asset": {"version": "2.0", "generator": "spheretrace"},
        "scene": 0,
        "scenes": [{"nodes": if has_mesh { json!([0]) } else { json!([]) }}],
    });
    if has_mesh {
        push_vec3(&mut bin, &mesh.positions, "POSITION", true);
        push_vec3(&mut bin, &mesh.normals, "NORMAL", false);
        if let Some(c) = &mesh.colors {
            push_vec3(&mut bin, c, "COLOR_0", false);
        }
        let offset = bin.len();
        for t in &mesh.triangles {
            for i in t {
                bin.extend_from_slice(&i.to_le_bytes());
            }
        }
        views.push(json!({"buffer": 0, "byteOffset": offset, "byteLength": bin.len() - offset, "target": 34963}));
        accessors.push(json!({
            "bufferView": views.len() - 1, "componentType": 5125, "count": 3 * mesh.triangles.len(), "type": "SCALAR"
        }));
        let indices = accessors.len() - 1;
        doc["nodes"] = json!([{"mesh": 0}]);
        doc["meshes"] = json!([{"primitives": [{"attributes": attributes, "indices": indices, "mode": 4}]}]);
        doc["accessors"] = json!(accessors);
        doc["bufferViews"] = json!(views);
        doc["buffers"] = json!([{"byteLength": bin.len()}]);
    }
    let mut text = serde_json::to_vec(&doc).map_err(io::Error::other)?;
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let bin_chunk = if bin.is_empty() { 0 } else { 8 + bin.len() };
    let total = 12 + 8 + text.len() + bin_chunk;
    let total =
        u32::try_from(total).map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "mesh too large for glTF"))?;
    out.write_all(b"glTF")?;
    out.write_all(&2u32.to_le_bytes())?;
    out.write_all(&total.to_le_bytes())?;
    out.write_all(&(text.len() as u32).to_le_bytes())?;
    out.write_all(b"JSON")?;
    out.write_all(&text)?;
    if !bin.is_empty() {
        out.write_all(&(bin.len() as u32).to_le_bytes())?;
        out.write_all(b"BIN\0")?;
        out.write_all(&bin)?;
    }
    Ok(())
}
