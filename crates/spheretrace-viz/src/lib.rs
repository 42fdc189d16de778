//! # spheretrace-viz
//!
//! Pictures of the algorithm: 2D diagrams of sphere tracing (the paper's
//! Figures 1 and 2, from any scene), slices of a distance field with
//! contours and a colour bar, written as SVG or PNG.
//!
//! The pipeline, as the modules: [`plane`] (the slicing plane and its 2D
//! coordinates) → [`slice`] (the field sampled on the plane, marching-squares
//! contours) and [`trace`] (rays in the plane, sphere-traced with every
//! step recorded, as the renderer marches) → [`diagram`] (composing the
//! picture) → [`figure`] (drawing items, written as SVG or rasterised to
//! PNG) → [`write_figure`] (the file, atomically).
//!
//! ```
//! use spheretrace_core::{plane, sphere};
//! use spheretrace_viz::{diagram, DiagramOptions, TraceParams};
//!
//! let scene = sphere(1.0).translate(0.0, 1.0, 0.0) | plane(glam::Vec3::Y, 0.0);
//! let opts = DiagramOptions {
//!     plane: "z=0".parse().unwrap(),
//!     rays: vec!["-3,2.5,0:1,-0.4,0".parse().unwrap()],
//!     width: 400,
//!     height: 300,
//!     contours: 0,
//!     view: None,
//!     colorbar: false,
//!     trace: TraceParams { max_steps: 64, max_distance: 100.0, epsilon: 1e-3 },
//!     title: None,
//! };
//! let svg = diagram(&scene, &opts).unwrap().to_svg();
//! assert!(svg.contains("class=\"step-circle\""));
//! ```

pub mod diagram;
pub mod error;
pub mod figure;
pub mod plane;
pub mod slice;
pub mod trace;

use std::io::Write as _;
use std::path::Path;

pub use diagram::{diagram, DiagramOptions};
pub use error::VizError;
pub use figure::Figure;
pub use plane::Plane;
pub use slice::{Slice, View};
pub use trace::{trace, RaySpec, Step, Trace, TraceParams};

use spheretrace_render::output::{self, EncodeError};

/// The smallest figure side in pixels (room for the axes).
pub const MIN_SIDE: u32 = 64;
/// The largest figure side in pixels.
pub const MAX_SIDE: u32 = 8192;

/// Parses `WxH` (each side in [`MIN_SIDE`]`..=`[`MAX_SIDE`]).
pub fn parse_size(spec: &str) -> Result<(u32, u32), VizError> {
    let bad = |reason: String| VizError::BadSize { spec: spec.to_string(), reason, min: MIN_SIDE, max: MAX_SIDE };
    let Some((w, h)) = spec.trim().split_once(['x', 'X']) else {
        return Err(bad("no 'x' between the width and the height".to_string()));
    };
    let side = |s: &str, name: &str| -> Result<u32, VizError> {
        let v: u32 = s.trim().parse().map_err(|_| bad(format!("the {name} '{}' is not a whole number", s.trim())))?;
        if !(MIN_SIDE..=MAX_SIDE).contains(&v) {
            return Err(bad(format!("the {name} {v} is out of range")));
        }
        Ok(v)
    };
    Ok((side(w, "width")?, side(h, "height")?))
}

/// The file formats of a figure, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FigureFormat {
    Svg,
    Png,
}

impl FigureFormat {
    /// The format of `path` from its extension (`.svg` or `.png`, any case).
    pub fn from_path(path: &Path) -> Result<FigureFormat, VizError> {
        let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("svg") => Ok(FigureFormat::Svg),
            Some("png") => Ok(FigureFormat::Png),
            _ => Err(VizError::UnsupportedFormat {
                path: path.to_path_buf(),
                ext: ext.map_or_else(|| "(none)".to_string(), |e| format!("'.{e}'")),
            }),
        }
    }
}

/// Writes `figure` to `path` as SVG or PNG by its extension, atomically
/// ([`output::write_atomic`]: an existing file is replaced only by a
/// complete new one).
pub fn write_figure(path: &Path, figure: &Figure) -> Result<(), VizError> {
    let bytes = match FigureFormat::from_path(path)? {
        FigureFormat::Svg => figure.to_svg().into_bytes(),
        FigureFormat::Png => figure.to_png().map_err(|e| {
            VizError::Output(output::OutputError::Write { path: path.to_path_buf(), source: EncodeError::from(e) })
        })?,
    };
    output::write_atomic(path, |out| Ok(out.write_all(&bytes)?))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes() {
        assert_eq!(parse_size("800x600").unwrap(), (800, 600));
        assert_eq!(parse_size(" 64X8192 ").unwrap(), (64, 8192));
        let e = parse_size("800").unwrap_err().to_string();
        assert!(e.contains("no 'x'") && e.contains("expected WxH"), "{e}");
        assert!(parse_size("0x600").unwrap_err().to_string().contains("width 0 is out of range"));
        assert!(parse_size("800x9999").unwrap_err().to_string().contains("height 9999"));
        assert!(parse_size("axb").unwrap_err().to_string().contains("'a' is not a whole number"));
    }

    #[test]
    fn formats() {
        assert_eq!(FigureFormat::from_path(Path::new("a.SVG")).unwrap(), FigureFormat::Svg);
        assert_eq!(FigureFormat::from_path(Path::new("a.png")).unwrap(), FigureFormat::Png);
        let e = FigureFormat::from_path(Path::new("a.jpg")).unwrap_err().to_string();
        assert!(e.contains("'.jpg'") && e.contains(".svg, .png"), "{e}");
    }
}
