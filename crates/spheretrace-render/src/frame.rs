//! The result of a render: the beauty image and the AOVs.

use glam::Vec3;

/// Arbitrary output variables a render can produce besides the colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Aov {
    /// t along the unit-length ray; +inf for a miss.
    Depth,
    /// World-space unit normal; (0, 0, 0) for a miss.
    Normal,
    /// Number of sphere-tracing steps of the primary ray.
    Steps,
    /// World-space hit position; (+inf, +inf, +inf) for a miss.
    Position,
    /// The albedo (linear RGB) of the material at the hit; (0, 0, 0) for a
    /// miss.
    Material,
}

impl Aov {
    pub const ALL: [Aov; 5] = [Aov::Depth, Aov::Normal, Aov::Steps, Aov::Position, Aov::Material];

    pub fn name(self) -> &'static str {
        match self {
            Aov::Depth => "depth",
            Aov::Normal => "normal",
            Aov::Steps => "steps",
            Aov::Position => "position",
            Aov::Material => "material",
        }
    }

    pub fn from_name(name: &str) -> Option<Aov> {
        Aov::ALL.into_iter().find(|a| a.name() == name)
    }

    /// Number of channels (1 or 3).
    pub fn channels(self) -> usize {
        match self {
            Aov::Depth | Aov::Steps => 1,
            Aov::Normal | Aov::Position | Aov::Material => 3,
        }
    }
}

/// A rendered frame, stored row-major with row 0 at the top. With several
/// samples per pixel the colour is their average, and the AOVs come from
/// the pixel-centre ray.
///
/// A rendered channel of 1 MiB or more has spare capacity (unused address
/// space, about 34 MiB in all) so that the allocator maps it fresh; call
/// `shrink_to_fit` on one kept for long among many.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    /// Linear RGB, before sRGB encoding.
    pub color: Vec<Vec3>,
    pub depth: Vec<f32>,
    pub normal: Vec<Vec3>,
    pub steps: Vec<u32>,
    pub position: Vec<Vec3>,
    pub material: Vec<Vec3>,
}

impl Frame {
    /// Index of pixel `(i, j)` (column from the left, row from the top).
    pub fn index(&self, i: u32, j: u32) -> usize {
        (j * self.width + i) as usize
    }

    /// The AOV as float32 channels, row-major, `channels()` values a pixel.
    pub fn aov_f32(&self, aov: Aov) -> Vec<f32> {
        match aov {
            Aov::Depth => self.depth.clone(),
            Aov::Steps => self.steps.iter().map(|&s| s as f32).collect(),
            Aov::Normal => self.normal.iter().flat_map(|v| v.to_array()).collect(),
            Aov::Position => self.position.iter().flat_map(|v| v.to_array()).collect(),
            Aov::Material => self.material.iter().flat_map(|v| v.to_array()).collect(),
        }
    }
}
