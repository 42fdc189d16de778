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

/// A set of a [`Frame`]'s channels: the colour and the AOVs. A render
/// stores only the channels of its `RenderOptions::channels` (all by
/// default) and leaves the others empty, so a depth-and-normal render
/// neither clears nor writes the memory of the rest.
///
/// ```
/// use spheretrace_render::{Aov, Channels};
/// let c = Channels::DEPTH | Channels::of(Aov::Normal);
/// assert!(c.contains(Channels::NORMAL) && !c.contains(Channels::COLOR));
/// assert_eq!(c.to_string(), "depth,normal");
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Channels(u8);

impl Channels {
    pub const NONE: Channels = Channels(0);
    pub const COLOR: Channels = Channels(1);
    pub const DEPTH: Channels = Channels(1 << 1);
    pub const NORMAL: Channels = Channels(1 << 2);
    pub const STEPS: Channels = Channels(1 << 3);
    pub const POSITION: Channels = Channels(1 << 4);
    pub const MATERIAL: Channels = Channels(1 << 5);
    pub const ALL: Channels = Channels(0b11_1111);

    /// The channel of `aov`.
    pub fn of(aov: Aov) -> Channels {
        match aov {
            Aov::Depth => Channels::DEPTH,
            Aov::Normal => Channels::NORMAL,
            Aov::Steps => Channels::STEPS,
            Aov::Position => Channels::POSITION,
            Aov::Material => Channels::MATERIAL,
        }
    }

    /// Whether every channel of `other` is in `self`.
    pub fn contains(self, other: Channels) -> bool {
        self.0 & other.0 == other.0
    }

    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
}

impl std::ops::BitOr for Channels {
    type Output = Channels;
    fn bitor(self, o: Channels) -> Channels {
        Channels(self.0 | o.0)
    }
}

impl std::ops::BitOrAssign for Channels {
    fn bitor_assign(&mut self, o: Channels) {
        self.0 |= o.0;
    }
}

impl Default for Channels {
    /// All channels.
    fn default() -> Self {
        Channels::ALL
    }
}

/// The names, comma-separated, in the order color, depth, normal, steps,
/// position, material ("none" for the empty set).
impl std::fmt::Display for Channels {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.is_empty() {
            return f.write_str("none");
        }
        let names = std::iter::once(("color", Channels::COLOR))
            .chain(Aov::ALL.iter().map(|&a| (a.name(), Channels::of(a))))
            .filter(|&(_, c)| self.contains(c))
            .map(|(n, _)| n);
        for (k, n) in names.enumerate() {
            if k > 0 {
                f.write_str(",")?;
            }
            f.write_str(n)?;
        }
        Ok(())
    }
}

/// A rendered frame, stored row-major with row 0 at the top. With several
/// samples per pixel the colour is their average, and the AOVs come from
/// the pixel-centre ray.
///
/// A channel the render was not asked for ([`Channels`]) is empty.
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
    /// The channels that hold a value for every pixel.
    pub fn channels(&self) -> Channels {
        let n = self.width as usize * self.height as usize;
        let mut c = Channels::NONE;
        for (len, ch) in [
            (self.color.len(), Channels::COLOR),
            (self.depth.len(), Channels::DEPTH),
            (self.normal.len(), Channels::NORMAL),
            (self.steps.len(), Channels::STEPS),
            (self.position.len(), Channels::POSITION),
            (self.material.len(), Channels::MATERIAL),
        ] {
            if len == n {
                c |= ch;
            }
        }
        c
    }

    /// Empties the channels not in `keep`.
    pub fn retain(&mut self, keep: Channels) {
        fn clear<T>(v: &mut Vec<T>, kept: bool) {
            if !kept {
                *v = Vec::new();
            }
        }
        clear(&mut self.color, keep.contains(Channels::COLOR));
        clear(&mut self.depth, keep.contains(Channels::DEPTH));
        clear(&mut self.normal, keep.contains(Channels::NORMAL));
        clear(&mut self.steps, keep.contains(Channels::STEPS));
        clear(&mut self.position, keep.contains(Channels::POSITION));
        clear(&mut self.material, keep.contains(Channels::MATERIAL));
    }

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
