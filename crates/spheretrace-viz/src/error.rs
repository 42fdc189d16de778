//! The errors of spheretrace-viz: bad specifications (planes, rays, sizes,
//! views) and failed writes.

use std::path::PathBuf;

/// Why a diagram could not be made or written.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// A `--plane` that does not parse or is degenerate.
    #[error("invalid plane '{spec}': {reason} (expected x=C, y=C, z=C, or three points X,Y,Z;X,Y,Z;X,Y,Z)")]
    BadPlane { spec: String, reason: String },
    /// A `--ray` that does not parse.
    #[error("invalid ray '{spec}': {reason} (expected OX,OY,OZ:DX,DY,DZ)")]
    BadRay { spec: String, reason: String },
    /// A ray that does not lie in the diagram's plane.
    #[error("ray '{spec}' does not lie in the plane {plane}: {reason}")]
    RayNotInPlane { spec: String, plane: String, reason: String },
    /// A `--size` that does not parse or is out of range.
    #[error("invalid size '{spec}': {reason} (expected WxH, e.g. 800x600, each side in {min}..={max})")]
    BadSize { spec: String, reason: String, min: u32, max: u32 },
    /// A `--view` that does not parse or is empty.
    #[error("invalid view '{spec}': {reason} (expected U0,V0:U1,V1, the plane coordinates of two opposite corners)")]
    BadView { spec: String, reason: String },
    /// An output path whose extension is neither `.svg` nor `.png`.
    #[error("{}: unsupported file extension {ext} (supported: .svg, .png)", path.display())]
    UnsupportedFormat { path: PathBuf, ext: String },
    /// Writing the file failed.
    #[error(transparent)]
    Output(#[from] spheretrace_render::output::OutputError),
}
