//! A figure as a list of drawing items in pixel coordinates (origin top
//! left, y down), written as SVG ([`Figure::to_svg`], with the `svg`
//! crate) or rasterised to PNG ([`Figure::to_png`], with tiny-skia; text
//! in the built-in bitmap font of [`spheretrace_render::font`], so no font
//! file is needed). Both backends draw the same items in the same order.
//!
//! Items carry a `class` (SVG `class` attribute) and optional `data-*`
//! attributes, so that the SVG can be read back by tools and tests (e.g.
//! the world-space radius of every step circle).

use base64::Engine as _;
use glam::Vec2;
use svg::node::element as el;
use svg::Node as _;
use tiny_skia::{FillRule, Mask, Paint, PathBuilder, Pixmap, Rect, Stroke, StrokeDash, Transform};

use spheretrace_render::font;

/// An sRGB colour with alpha, 8 bits a channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Color(pub [u8; 4]);

impl Color {
    pub const BLACK: Color = Color([0, 0, 0, 255]);
    pub const WHITE: Color = Color([255, 255, 255, 255]);

    pub const fn rgb(r: u8, g: u8, b: u8) -> Color {
        Color([r, g, b, 255])
    }

    pub const fn with_alpha(self, a: u8) -> Color {
        Color([self.0[0], self.0[1], self.0[2], a])
    }

    fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0[0], self.0[1], self.0[2])
    }

    fn opacity(self) -> f32 {
        self.0[3] as f32 / 255.0
    }

    fn skia(self) -> tiny_skia::Color {
        let [r, g, b, a] = self.0;
        tiny_skia::Color::from_rgba8(r, g, b, a)
    }
}

/// How a stroke is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pen {
    pub color: Color,
    pub width: f32,
    /// Dash and gap lengths, or solid.
    pub dash: Option<(f32, f32)>,
}

impl Pen {
    pub const fn solid(color: Color, width: f32) -> Pen {
        Pen { color, width, dash: None }
    }
}

/// Horizontal alignment of text about its anchor point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    Start,
    Middle,
    End,
}

/// An RGB raster, row-major from the top, 3 bytes a pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Raster {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

/// One drawing item.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape2 {
    /// A raster stretched over the rectangle `(x, y, w, h)`.
    Image {
        rect: [f32; 4],
        raster: Raster,
    },
    Rect {
        rect: [f32; 4],
        fill: Option<Color>,
        pen: Option<Pen>,
    },
    Polyline {
        points: Vec<Vec2>,
        pen: Pen,
    },
    Circle {
        center: Vec2,
        radius: f32,
        fill: Option<Color>,
        pen: Option<Pen>,
    },
    /// Text whose baseline starts (or is centred, or ends) at `at`; `size`
    /// is the height of a capital in pixels.
    Text {
        at: Vec2,
        text: String,
        size: f32,
        color: Color,
        anchor: Anchor,
        halo: Option<Color>,
    },
}

/// An item with its SVG class and data attributes, and whether it is
/// clipped to the figure's plot rectangle.
#[derive(Clone, Debug, PartialEq)]
pub struct Item {
    pub shape: Shape2,
    pub class: &'static str,
    pub data: Vec<(&'static str, String)>,
    pub clipped: bool,
}

/// A figure: a size in pixels, a plot rectangle that clipped items stay
/// inside, and items drawn in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub width: u32,
    pub height: u32,
    /// `(x, y, w, h)` in pixels.
    pub plot: [f32; 4],
    pub title: Option<String>,
    pub items: Vec<Item>,
}

impl Figure {
    pub fn new(width: u32, height: u32, plot: [f32; 4]) -> Figure {
        Figure { width, height, plot, title: None, items: Vec::new() }
    }

    /// Adds an item clipped to the plot rectangle.
    pub fn plot_item(&mut self, class: &'static str, shape: Shape2) -> &mut Item {
        self.items.push(Item { shape, class, data: Vec::new(), clipped: true });
        self.items.last_mut().expect("just pushed")
    }

    /// Adds an item outside the clip (axes, labels, colour bars).
    pub fn item(&mut self, class: &'static str, shape: Shape2) -> &mut Item {
        self.items.push(Item { shape, class, data: Vec::new(), clipped: false });
        self.items.last_mut().expect("just pushed")
    }

    /// The figure as an SVG document.
    pub fn to_svg(&self) -> String {
        let [px, py, pw, ph] = self.plot;
        let mut doc = svg::Document::new()
            .set("width", self.width)
            .set("height", self.height)
            .set("viewBox", (0, 0, self.width, self.height))
            .set("font-family", "DejaVu Sans Mono, Menlo, Consolas, monospace");
        if let Some(t) = &self.title {
            doc.append(el::Title::new(t.as_str()));
        }
        let clip = el::ClipPath::new()
            .set("id", "plot")
            .add(el::Rectangle::new().set("x", px).set("y", py).set("width", pw).set("height", ph));
        doc.append(el::Definitions::new().add(clip));
        let mut plot = el::Group::new().set("clip-path", "url(#plot)").set("class", "plot");
        let mut outside = el::Group::new().set("class", "annotations");
        for item in &self.items {
            let node = svg_node(item);
            if item.clipped {
                plot.append(node);
            } else {
                outside.append(node);
            }
        }
        doc.append(plot);
        doc.append(outside);
        let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        s.push_str(&doc.to_string());
        s.push('\n');
        s
    }

    /// The figure rasterised: an opaque RGBA pixmap of the figure's size
    /// on a white background.
    pub fn to_pixmap(&self) -> Pixmap {
        let mut pm = Pixmap::new(self.width, self.height).expect("figure size checked by the caller");
        pm.fill(tiny_skia::Color::WHITE);
        let [px, py, pw, ph] = self.plot;
        let mut mask = Mask::new(self.width, self.height).expect("same size");
        if let Some(r) = Rect::from_xywh(px, py, pw, ph) {
            mask.fill_path(&PathBuilder::from_rect(r), FillRule::Winding, false, Transform::identity());
        }
        for item in &self.items {
            draw(&mut pm, &item.shape, item.clipped.then_some(&mask));
        }
        pm
    }

    /// The figure as PNG bytes (8-bit RGB).
    pub fn to_png(&self) -> Result<Vec<u8>, png::EncodingError> {
        let pm = self.to_pixmap();
        // The background is opaque, so the premultiplied pixels are the
        // straight ones.
        let rgb: Vec<u8> = pm.data().chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
        encode_png(self.width, self.height, &rgb)
    }
}

/// 8-bit RGB PNG bytes.
pub fn encode_png(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    let mut w = enc.write_header()?;
    w.write_image_data(rgb)?;
    w.finish()?;
    Ok(out)
}

/// Rounds SVG coordinates to 0.01 px, which keeps files small.
fn r2(x: f32) -> f32 {
    (x * 100.0).round() / 100.0
}

fn set_pen<T: svg::Node>(node: &mut T, pen: Option<&Pen>) {
    match pen {
        Some(p) => {
            node.assign("stroke", p.color.hex());
            if p.color.0[3] != 255 {
                node.assign("stroke-opacity", r2(p.color.opacity()));
            }
            node.assign("stroke-width", r2(p.width));
            if let Some((a, b)) = p.dash {
                node.assign("stroke-dasharray", format!("{} {}", r2(a), r2(b)));
            }
        }
        None => node.assign("stroke", "none"),
    }
}

fn set_fill<T: svg::Node>(node: &mut T, fill: Option<Color>) {
    match fill {
        Some(c) => {
            node.assign("fill", c.hex());
            if c.0[3] != 255 {
                node.assign("fill-opacity", r2(c.opacity()));
            }
        }
        None => node.assign("fill", "none"),
    }
}

fn svg_node(item: &Item) -> Box<dyn svg::Node> {
    fn finish<T: svg::Node + 'static>(mut node: T, item: &Item) -> Box<dyn svg::Node> {
        node.assign("class", item.class);
        for (k, v) in &item.data {
            node.assign(format!("data-{k}"), v.as_str());
        }
        Box::new(node)
    }
    match &item.shape {
        Shape2::Image { rect: [x, y, w, h], raster } => {
            let png = encode_png(raster.width, raster.height, &raster.rgb).expect("in-memory PNG");
            let href = format!("data:image/png;base64,{}", base64::engine::general_purpose::STANDARD.encode(png));
            finish(
                el::Image::new()
                    .set("x", r2(*x))
                    .set("y", r2(*y))
                    .set("width", r2(*w))
                    .set("height", r2(*h))
                    .set("preserveAspectRatio", "none")
                    .set("image-rendering", "optimizeQuality")
                    .set("href", href),
                item,
            )
        }
        Shape2::Rect { rect: [x, y, w, h], fill, pen } => {
            let mut n =
                el::Rectangle::new().set("x", r2(*x)).set("y", r2(*y)).set("width", r2(*w)).set("height", r2(*h));
            set_fill(&mut n, *fill);
            set_pen(&mut n, pen.as_ref());
            finish(n, item)
        }
        Shape2::Polyline { points, pen } => {
            let pts: Vec<String> = points.iter().map(|p| format!("{},{}", r2(p.x), r2(p.y))).collect();
            let mut n = el::Polyline::new().set("points", pts.join(" "));
            set_fill(&mut n, None);
            set_pen(&mut n, Some(pen));
            n.assign("stroke-linejoin", "round");
            n.assign("stroke-linecap", "round");
            finish(n, item)
        }
        Shape2::Circle { center, radius, fill, pen } => {
            let mut n = el::Circle::new().set("cx", r2(center.x)).set("cy", r2(center.y)).set("r", r2(*radius));
            set_fill(&mut n, *fill);
            set_pen(&mut n, pen.as_ref());
            finish(n, item)
        }
        Shape2::Text { at, text, size, color, anchor, halo } => {
            // A capital is about 0.73 em in common monospace fonts.
            let mut n = el::Text::new(text.as_str())
                .set("x", r2(at.x))
                .set("y", r2(at.y))
                .set("font-size", r2(size / 0.73))
                .set(
                    "text-anchor",
                    match anchor {
                        Anchor::Start => "start",
                        Anchor::Middle => "middle",
                        Anchor::End => "end",
                    },
                );
            set_fill(&mut n, Some(*color));
            if let Some(h) = halo {
                n.assign("stroke", h.hex());
                n.assign("stroke-width", r2(size * 0.35));
                n.assign("stroke-opacity", r2(h.opacity()));
                n.assign("stroke-linejoin", "round");
                n.assign("paint-order", "stroke");
            }
            finish(n, item)
        }
    }
}

fn paint(color: Color) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(color.skia());
    p.anti_alias = true;
    p
}

fn stroke_of(pen: &Pen) -> Stroke {
    let mut s = Stroke { width: pen.width, line_join: tiny_skia::LineJoin::Round, ..Stroke::default() };
    s.line_cap = tiny_skia::LineCap::Round;
    if let Some((a, b)) = pen.dash {
        s.dash = StrokeDash::new(vec![a, b], 0.0);
        s.line_cap = tiny_skia::LineCap::Butt;
    }
    s
}

fn draw(pm: &mut Pixmap, shape: &Shape2, mask: Option<&Mask>) {
    let id = Transform::identity();
    match shape {
        Shape2::Image { rect: [x, y, w, h], raster } => {
            let Some(mut src) = Pixmap::new(raster.width, raster.height) else { return };
            for (d, s) in src.data_mut().chunks_exact_mut(4).zip(raster.rgb.chunks_exact(3)) {
                d.copy_from_slice(&[s[0], s[1], s[2], 255]);
            }
            let t = Transform::from_row(w / raster.width as f32, 0.0, 0.0, h / raster.height as f32, *x, *y);
            let quality = if (*w - raster.width as f32).abs() < 0.5 && (*h - raster.height as f32).abs() < 0.5 {
                tiny_skia::FilterQuality::Nearest
            } else {
                tiny_skia::FilterQuality::Bilinear
            };
            let ps = tiny_skia::PixmapPaint { quality, ..Default::default() };
            pm.draw_pixmap(0, 0, src.as_ref(), &ps, t, mask);
        }
        Shape2::Rect { rect: [x, y, w, h], fill, pen } => {
            let Some(r) = Rect::from_xywh(*x, *y, *w, *h) else { return };
            let path = PathBuilder::from_rect(r);
            if let Some(c) = fill {
                pm.fill_path(&path, &paint(*c), FillRule::Winding, id, mask);
            }
            if let Some(p) = pen {
                pm.stroke_path(&path, &paint(p.color), &stroke_of(p), id, mask);
            }
        }
        Shape2::Polyline { points, pen } => {
            let mut pb = PathBuilder::new();
            for (k, p) in points.iter().enumerate() {
                if k == 0 {
                    pb.move_to(p.x, p.y);
                } else {
                    pb.line_to(p.x, p.y);
                }
            }
            if let Some(path) = pb.finish() {
                pm.stroke_path(&path, &paint(pen.color), &stroke_of(pen), id, mask);
            }
        }
        Shape2::Circle { center, radius, fill, pen } => {
            // tiny-skia refuses zero-radius circles; the item is invisible then.
            let Some(path) = PathBuilder::from_circle(center.x, center.y, radius.max(0.01)) else { return };
            if let Some(c) = fill {
                pm.fill_path(&path, &paint(*c), FillRule::Winding, id, mask);
            }
            if let Some(p) = pen {
                pm.stroke_path(&path, &paint(p.color), &stroke_of(p), id, mask);
            }
        }
        Shape2::Text { at, text, size, color, anchor, halo } => {
            let scale = (size / font::GLYPH_HEIGHT as f32).round().max(1.0);
            let (tw, th) = font::text_size(text);
            let (tw, th) = (tw as f32 * scale, th as f32 * scale);
            let x0 = match anchor {
                Anchor::Start => at.x,
                Anchor::Middle => at.x - 0.5 * tw,
                Anchor::End => at.x - tw,
            }
            .round();
            let y0 = (at.y - th).round();
            if let Some(h) = halo {
                if let Some(r) = Rect::from_xywh(x0 - scale, y0 - scale, tw + 2.0 * scale, th + 2.0 * scale) {
                    pm.fill_rect(r, &paint(*h), id, mask);
                }
            }
            let mut p = paint(*color);
            p.anti_alias = false;
            font::for_each_pixel(text, |gx, gy| {
                if let Some(r) = Rect::from_xywh(x0 + gx as f32 * scale, y0 + gy as f32 * scale, scale, scale) {
                    pm.fill_rect(r, &p, id, mask);
                }
            });
        }
    }
}
