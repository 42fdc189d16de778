//! The image loop: tiles, samples and threads. The per-ray work lives in
//! [`crate::march`] and [`crate::shade`].
//!
//! The image is cut into [`TILE_SIZE`]² tiles rendered in parallel with
//! rayon. Every pixel depends only on the scene and its own coordinates,
//! and per-tile counters are integers summed after the fact, so the frame
//! and the stats are bit-identical for any thread count and any schedule.
//!
//! # Antialiasing
//!
//! With `spp = s > 1` each pixel averages an `s × s` regular stratified
//! grid, sample `(a, b)` at `(i + (a + ½)/s, j + (b + ½)/s)`; no random
//! jitter, so there is no noise and nothing to seed. The AOVs come from the
//! pixel-centre ray: for odd `s` it is the middle grid sample, for even `s`
//! an extra, unshaded probe ray (counted in the stats).
//!
//! With `adaptive`, a first pass traces the centre ray of every pixel, then
//! pixels that differ from a neighbour (hit vs. miss, a depth jump, a
//! normal crease, a material change or a visible colour step, see
//! [`edge_mask`]) get the full grid in a second pass.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use glam::Vec3;
use rayon::prelude::*;

use crate::camera::{Footprint, Ray, RayGenerator};
use crate::frame::{Channels, Frame};
use crate::march::{Field, March, PreparedField};
use crate::packet::PacketTracer;
use crate::scene::{Engine, Epsilon, NormalMethod, Scene, Settings, ShadowMode};
use crate::shade::{visibility, PixelSample, PreparedLight, Shader, ShadowRay, Surface, Traced};

/// Tiles are `TILE_SIZE × TILE_SIZE` pixels (smaller at the right and
/// bottom edges).
pub const TILE_SIZE: u32 = 32;
/// The packet marcher works on sub-tiles of `PACKET_TILE × PACKET_TILE`
/// pixels, each with its own candidate objects.
pub const PACKET_TILE: u32 = 8;
/// Largest image side accepted.
pub const MAX_SIDE: u32 = 32768;
/// Largest pixel count accepted (2^28, about 15 GB of frame buffers).
pub const MAX_PIXELS: u64 = 1 << 28;
/// Largest `spp` (grid side) accepted: 256 samples per pixel.
pub const MAX_SPP: u32 = 16;
/// Largest reflection depth accepted.
pub const MAX_BOUNCES: u32 = 16;

/// Image size and sampling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    pub width: u32,
    pub height: u32,
    /// Supersampling: `spp × spp` stratified samples per pixel (1: one ray
    /// through the pixel centre).
    pub spp: u32,
    /// Worker threads; `None` uses all cores (rayon's global pool, or the
    /// pool the call is made from). A pool of `Some(n)` threads is made
    /// once and kept for later renders. The image does not depend on it.
    pub threads: Option<usize>,
    /// Supersample only pixels on edges (depth, normal or material
    /// discontinuities) when `spp > 1`.
    pub adaptive: bool,
    /// The frame's channels to store; the others come back empty, and
    /// their memory is neither cleared nor written. All by default.
    pub channels: Channels,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions { width: 1280, height: 720, spp: 1, threads: None, adaptive: false, channels: Channels::ALL }
    }
}

/// Counters gathered during a render.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderStats {
    /// Primary rays traced (including supersamples and AOV probe rays).
    pub primary_rays: u64,
    /// Sphere-tracing steps of those primary rays.
    pub primary_steps: u64,
    /// Distance-field evaluations of every kind (march, refinement,
    /// normals, materials, shadows, AO, reflections).
    pub evaluations: u64,
    /// Pixels that got the full `spp × spp` grid (all of them unless
    /// `adaptive`).
    pub supersampled_pixels: u64,
    /// Tiles rendered, summed over passes.
    pub tiles: u64,
}

impl RenderStats {
    /// Mean sphere-tracing steps per primary ray.
    pub fn mean_steps(&self) -> f64 {
        if self.primary_rays == 0 {
            0.0
        } else {
            self.primary_steps as f64 / self.primary_rays as f64
        }
    }

    fn add(&mut self, o: &RenderStats) {
        self.primary_rays += o.primary_rays;
        self.primary_steps += o.primary_steps;
        self.evaluations += o.evaluations;
        self.supersampled_pixels += o.supersampled_pixels;
        self.tiles += o.tiles;
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("invalid image size {width}x{height}: {why}")]
    BadSize { width: u32, height: u32, why: &'static str },
    #[error("invalid option: {0}")]
    BadOption(String),
    #[error("could not start worker threads: {0}")]
    Threads(String),
    /// The scene's camera, lights, settings or shape cannot be rendered.
    #[error("invalid scene: {0}")]
    BadScene(String),
}

/// Progress callback: `(tiles_done, tiles_total)`, called from worker threads.
pub type Progress<'a> = &'a (dyn Fn(u64, u64) + Sync);

/// Renders `scene` at the size and sampling of `opts`.
///
/// Fails without rendering anything if the options or the scene are
/// invalid (see [`RenderError`]). `progress` is called once per finished
/// tile, from the worker threads, with the number of tiles done so far and
/// the total (which counts both passes of an adaptive render).
pub fn render(
    scene: &Scene,
    opts: &RenderOptions,
    progress: Progress<'_>,
) -> Result<(Frame, RenderStats), RenderError> {
    run(scene, opts, false, progress)
}

/// Renders only the geometry of `scene`: depth, normal, position and steps
/// of the ray through each pixel centre, with no shading, shadows or
/// materials (the frame's `color` and `material`, if `opts.channels` asks
/// for them, are zero). `opts.spp` and `opts.adaptive` are ignored. This,
/// with `opts.channels` the depth and normals, is what depth-and-normal
/// benchmarks measure.
pub fn render_geometry(
    scene: &Scene,
    opts: &RenderOptions,
    progress: Progress<'_>,
) -> Result<(Frame, RenderStats), RenderError> {
    let opts = RenderOptions { spp: 1, adaptive: false, ..*opts };
    run(scene, &opts, true, progress)
}

fn run(
    scene: &Scene,
    opts: &RenderOptions,
    geometry: bool,
    progress: Progress<'_>,
) -> Result<(Frame, RenderStats), RenderError> {
    check_options(opts)?;
    let camera =
        RayGenerator::new(&scene.camera, opts.width, opts.height).map_err(|e| RenderError::BadScene(e.to_string()))?;
    check_settings(&scene.settings)?;
    let l = scene.shape.lipschitz();
    if !(l.is_finite() && l > 0.0) {
        return Err(RenderError::BadScene(format!("shape has Lipschitz bound {l}; it must be finite and positive")));
    }
    let lights =
        scene.lights.iter().map(PreparedLight::new).collect::<Result<Vec<_>, _>>().map_err(RenderError::BadScene)?;
    let engine = scene.settings.engine;
    let compile = engine != Engine::Reference;
    // Prepared and rendered in the render's threads.
    let go = || {
        let prepared = if scene.settings.pruning {
            PreparedField::new(&scene.shape, compile)
        } else {
            PreparedField::unpruned(&scene.shape, compile)
        };
        let job = Job { scene, camera, lights, opts: *opts, prepared, packets: engine == Engine::Packet, geometry };
        job.run(progress)
    };
    match opts.threads {
        None => Ok(go()),
        Some(n) => Ok(thread_pool(n)?.install(go)),
    }
}

/// A pool of `n` worker threads, kept for the renders that ask for `n`
/// again: a fresh pool for every render cost thread starts, and threads
/// with cold caches, on every frame. The pools of the last few sizes asked
/// for are kept, their threads asleep between renders.
fn thread_pool(n: usize) -> Result<std::sync::Arc<rayon::ThreadPool>, RenderError> {
    use std::sync::{Arc, Mutex};
    const KEPT: usize = 4;
    static POOLS: Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>> = Mutex::new(Vec::new());
    let mut pools = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(k) = pools.iter().position(|(m, _)| *m == n) {
        // Most recently used last.
        let entry = pools.remove(k);
        let pool = entry.1.clone();
        pools.push(entry);
        return Ok(pool);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .thread_name(|i| format!("spheretrace-{i}"))
        .build()
        .map_err(|e| RenderError::Threads(e.to_string()))?;
    let pool = Arc::new(pool);
    if pools.len() == KEPT {
        pools.remove(0);
    }
    pools.push((n, pool.clone()));
    Ok(pool)
}

fn check_options(opts: &RenderOptions) -> Result<(), RenderError> {
    let (width, height) = (opts.width, opts.height);
    let bad = |why| Err(RenderError::BadSize { width, height, why });
    if width == 0 || height == 0 {
        return bad("width and height must be positive");
    }
    if width > MAX_SIDE || height > MAX_SIDE {
        return bad("a side is larger than 32768 pixels");
    }
    if width as u64 * height as u64 > MAX_PIXELS {
        return bad("more than 2^28 pixels");
    }
    if opts.spp == 0 || opts.spp > MAX_SPP {
        return Err(RenderError::BadOption(format!(
            "spp must be in 1..={MAX_SPP} (an spp×spp grid), got {}",
            opts.spp
        )));
    }
    if opts.threads == Some(0) {
        return Err(RenderError::BadOption("threads must be at least 1".into()));
    }
    Ok(())
}

fn check_settings(s: &Settings) -> Result<(), RenderError> {
    let bad = |msg: String| Err(RenderError::BadScene(msg));
    let positive = |x: f32| x > 0.0 && x.is_finite();
    if s.max_distance.is_nan() || s.max_distance <= 0.0 {
        return bad(format!("max_distance must be positive, got {}", s.max_distance));
    }
    match s.epsilon {
        Epsilon::Absolute(e) if !positive(e) => return bad(format!("epsilon must be positive, got {e}")),
        Epsilon::PixelFootprint { factor, min } if !(factor >= 0.0 && factor.is_finite() && positive(min)) => {
            return bad(format!("pixel-footprint epsilon needs factor >= 0 and min > 0, got {factor} and {min}"))
        }
        _ => {}
    }
    let (NormalMethod::Central { delta } | NormalMethod::Tetrahedron { delta }) = s.normal;
    if !positive(delta) {
        return bad(format!("normal delta must be positive, got {delta}"));
    }
    if let Some(ao) = &s.ao {
        if !(positive(ao.step) && ao.strength >= 0.0 && ao.strength.is_finite() && ao.samples <= 64) {
            return bad(format!("ambient occlusion needs step > 0, strength >= 0 and at most 64 samples, got {ao:?}"));
        }
    }
    if let Some(fog) = &s.fog {
        if !(fog.density >= 0.0 && fog.density.is_finite() && fog.color.is_finite()) {
            return bad(format!("fog needs a finite colour and density >= 0, got {fog:?}"));
        }
    }
    if s.max_bounces > MAX_BOUNCES {
        return bad(format!("max_bounces must be at most {MAX_BOUNCES}, got {}", s.max_bounces));
    }
    if !s.ambient.is_finite() {
        return bad(format!("ambient light {} is not finite", s.ambient));
    }
    Ok(())
}

/// A rectangle of pixels `[x0, x0+w) × [y0, y0+h)`.
#[derive(Clone, Copy, Debug)]
struct Tile {
    x0: u32,
    y0: u32,
    w: u32,
    h: u32,
}

/// One validated render, shared by the worker threads.
struct Job<'a> {
    scene: &'a Scene,
    camera: RayGenerator,
    lights: Vec<PreparedLight>,
    opts: RenderOptions,
    /// Prepared (and compiled, but for [`Engine::Reference`]) once and
    /// shared by every tile.
    prepared: PreparedField,
    /// Primary rays go through the packet marcher ([`Engine::Packet`]).
    packets: bool,
    /// Depth and normals only ([`render_geometry`]).
    geometry: bool,
}

impl Job<'_> {
    fn shader(&self) -> Shader<'_> {
        let field = Field::prepared(&self.prepared);
        Shader::new(field, &self.scene.settings, &self.lights, self.camera.footprint_model())
    }

    fn run(&self, progress: Progress<'_>) -> (Frame, RenderStats) {
        let (w, h) = (self.opts.width, self.opts.height);
        let spp = self.opts.spp;
        let adaptive = self.opts.adaptive && spp > 1;
        let bands = h.div_ceil(TILE_SIZE);
        let total = bands as u64 * w.div_ceil(TILE_SIZE) as u64 * if adaptive { 2 } else { 1 };
        let done = AtomicU64::new(0);
        let tick = || progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);

        // The frame is written in place, tile by tile (see pass 1). Its
        // buffers start zeroed by the allocator, so what a geometry render
        // leaves alone (colour and material) costs nothing, and the
        // channels not asked for are not even allocated. An adaptive
        // render's edge mask reads them all.
        let stored = if adaptive { Channels::ALL } else { self.opts.channels };
        let n = (w * h) as usize;
        let mut frame = Frame {
            width: w,
            height: h,
            color: channel_buffer(stored.contains(Channels::COLOR), n),
            depth: channel_buffer(stored.contains(Channels::DEPTH), n),
            normal: channel_buffer(stored.contains(Channels::NORMAL), n),
            steps: channel_buffer(stored.contains(Channels::STEPS), n),
            position: channel_buffer(stored.contains(Channels::POSITION), n),
            material: channel_buffer(stored.contains(Channels::MATERIAL), n),
        };
        // Huge pages for the channels the render writes, the advice taken
        // in parallel (it may clear a first huge page of each).
        #[cfg(target_os = "linux")]
        {
            let shaded = !self.geometry;
            let f = &frame;
            [
                shaded.then(|| huge_page_span(&f.color)),
                Some(huge_page_span(&f.depth)),
                Some(huge_page_span(&f.normal)),
                Some(huge_page_span(&f.steps)),
                Some(huge_page_span(&f.position)),
                shaded.then(|| huge_page_span(&f.material)),
            ]
            .into_par_iter()
            .flatten()
            .for_each(|(start, len)| advise_huge_pages(start, len));
        }
        // Pass 1: every pixel, full grid or (adaptive) centre ray only. A
        // worker a thread takes the next tile until none is left: heavy
        // tiles are few, and a static split of them (bands, or rayon's
        // ranges of tiles) left a thread idle at the end.
        let first_spp = if adaptive { 1 } else { spp };
        let tiles: Vec<Tile> = (0..h.div_ceil(TILE_SIZE)).flat_map(|band| band_tiles(band, w, h)).collect();
        let shared = SharedFrame::new(&mut frame);
        let next = AtomicUsize::new(0);
        let workers = rayon::current_num_threads().clamp(1, tiles.len());
        let mut total_stats = (0..workers)
            .into_par_iter()
            .map(|_| {
                let mut stats = RenderStats::default();
                let mut scratch = self.packets.then(|| PacketScratch::new(self));
                while let Some(tile) = tiles.get(next.fetch_add(1, Ordering::Relaxed)) {
                    // SAFETY: each tile is taken once, and tiles do not
                    // overlap.
                    let mut out = unsafe { shared.tile(tile) };
                    let st = match &mut scratch {
                        Some(scratch) => self.render_tile_packets(tile, first_spp, &mut out, scratch),
                        None => self.render_tile(tile, first_spp, &mut out),
                    };
                    stats.add(&st);
                    tick();
                }
                stats
            })
            .reduce(RenderStats::default, |mut a, b| {
                a.add(&b);
                a
            });

        // Pass 2 (adaptive): the full grid on edge pixels only.
        if adaptive {
            let band_len = (TILE_SIZE * w) as usize;
            let mask = edge_mask_of(&frame);
            let Frame { color, depth, normal, steps, position, material, .. } = &mut frame;
            let aovs = (&depth[..], &normal[..], &steps[..], &position[..], &material[..]);
            let stats: Vec<RenderStats> = color
                .par_chunks_mut(band_len)
                .enumerate()
                .map(|(band, color)| {
                    let mut stats = RenderStats::default();
                    let base = band * band_len;
                    for tile in band_tiles(band as u32, w, h) {
                        let st = self.refine_tile(&tile, &mask, color, base, aovs);
                        stats.add(&st);
                        tick();
                    }
                    stats
                })
                .collect();
            for st in &stats {
                total_stats.add(st);
            }
        }
        frame.retain(self.opts.channels);
        (frame, total_stats)
    }

    /// Renders every pixel of `tile` with an `spp × spp` grid; returns the
    /// samples row-major within the tile.
    fn render_tile(&self, tile: &Tile, spp: u32, out: &mut TileOut<'_>) -> RenderStats {
        let mut shader = self.shader();
        let mut stats = RenderStats { tiles: 1, ..RenderStats::default() };
        for j in tile.y0..tile.y0 + tile.h {
            for i in tile.x0..tile.x0 + tile.w {
                let sample = if spp == 1 {
                    let ray = self.camera.pixel_ray(i, j);
                    let s = if self.geometry { shader.geometry(&ray) } else { shader.primary(&ray) };
                    stats.primary_rays += 1;
                    stats.primary_steps += s.steps as u64;
                    s
                } else {
                    stats.supersampled_pixels += 1;
                    self.grid_pixel(&mut shader, &mut stats, i, j, spp, None)
                };
                out.put(i, j, &sample, !self.geometry);
            }
        }
        stats.evaluations = shader.evaluations();
        stats
    }

    /// [`Job::render_tile`] with the packet marcher: [`PACKET_TILE`]²
    /// sub-tiles, each with its own candidate objects, traced a row of up
    /// to eight rays at a time for each sample position of the grid; the
    /// samples are then shaded one by one. The tiles a worker takes share
    /// `scratch`.
    fn render_tile_packets<'j>(
        &'j self,
        tile: &Tile,
        spp: u32,
        out: &mut TileOut<'_>,
        scratch: &mut PacketScratch<'j>,
    ) -> RenderStats {
        let PacketScratch { shader, tracer, shadows, rays, marches, normals, within } = scratch;
        let (shader_start, tracer_start) = (shader.evaluations(), tracer.evaluations());
        let mut stats = RenderStats { tiles: 1, ..RenderStats::default() };
        let params = shader.primary_params();
        // The widest pad any primary ray uses: that at the farthest point
        // of the shape's box (or at max_distance).
        let b = self.prepared.bounds();
        let far = if b.min.is_finite() && b.max.is_finite() {
            let (eye, f) = (self.scene.camera.eye, self.camera.forward());
            b.corners()
                .iter()
                .map(|&c| if self.camera.is_orthographic() { (c - eye).dot(f) } else { (c - eye).length() })
                .fold(0.0f32, f32::max)
        } else {
            params.max_distance
        };
        let pad = params.pad(far.min(params.max_distance) * 1.001);
        let (tw, th) = (tile.w as usize, tile.h as usize);
        let mut sums = vec![Vec3::ZERO; if self.geometry { 0 } else { tw * th }];
        // Sample positions within the pixel: (offset, shaded, gives the
        // AOVs). Even grids trace an extra, unshaded centre probe.
        let inv = 1.0 / spp as f32;
        let mid = (spp % 2 == 1).then_some(spp / 2);
        let mut samples = Vec::new();
        for b in 0..spp {
            for a in 0..spp {
                let off = ((a as f32 + 0.5) * inv, (b as f32 + 0.5) * inv);
                samples.push((off, true, mid == Some(a) && mid == Some(b)));
            }
        }
        if mid.is_none() {
            samples.push(((0.5, 0.5), false, true));
        }
        if spp > 1 {
            stats.supersampled_pixels = (tw * th) as u64;
        }
        // The whole tile's candidates first: the sub-tiles choose among
        // them, and a geometry render of a tile that meets nothing is done.
        let (x1, y1) = (tile.x0 + tile.w, tile.y0 + tile.h);
        tracer.tile_candidates(&self.camera, (tile.x0 as f32, tile.y0 as f32), (x1 as f32, y1 as f32), pad);
        if self.geometry && tracer.tile_meets_nothing() {
            stats.primary_rays += (tile.w * tile.h) as u64 * samples.len() as u64;
            for j in tile.y0..y1 {
                out.put_misses(j, tile.x0..x1);
            }
            return stats;
        }
        within.clear();
        within.extend_from_slice(tracer.candidates());
        for sy in (0..tile.h).step_by(PACKET_TILE as usize) {
            for sx in (0..tile.w).step_by(PACKET_TILE as usize) {
                let (x0, y0) = (tile.x0 + sx, tile.y0 + sy);
                let (x1, y1) = ((x0 + PACKET_TILE).min(tile.x0 + tile.w), (y0 + PACKET_TILE).min(tile.y0 + tile.h));
                let corners = ((x0 as f32, y0 as f32), (x1 as f32, y1 as f32));
                tracer.tile_candidates_within(&self.camera, corners.0, corners.1, pad, Some(within));
                if self.geometry && tracer.tile_meets_nothing() {
                    // Every ray misses without a step, and an unshaded miss
                    // is `MISS`.
                    stats.primary_rays += ((x1 - x0) * (y1 - y0)) as u64 * samples.len() as u64;
                    for j in y0..y1 {
                        out.put_misses(j, x0..x1);
                    }
                    continue;
                }
                for &((fx, fy), shaded, aov) in &samples {
                    let shade = shaded && !self.geometry;
                    rays.clear();
                    for j in y0..y1 {
                        self.camera.rays_row(x0..x1, fx, j as f32 + fy, rays);
                    }
                    tracer.trace(rays, &params, marches);
                    packet_normals(shader, tracer, rays, marches, normals);
                    if shade {
                        shadows.trace(shader, tracer, rays, marches, normals);
                    }
                    // Ray k is pixel (i, j), row by row (no division per ray).
                    let pixels = (y0..y1).flat_map(|j| (x0..x1).map(move |i| (i, j)));
                    for (k, ((ray, m), (i, j))) in rays.iter().zip(marches.iter()).zip(pixels).enumerate() {
                        if self.geometry && (!m.is_hit() || !normals[k].is_nan()) {
                            // What `put` would write of the geometry sample
                            // (`surface_given`, then `sample`), without
                            // building them.
                            stats.primary_rays += 1;
                            stats.primary_steps += m.steps as u64;
                            if !aov {
                                continue;
                            }
                            if !m.is_hit() {
                                out.put_miss(i, j, m.steps);
                            } else {
                                let (position, normal) = shader.geometry_given(ray, m, normals[k]);
                                out.put_geometry(i, j, m.t, normal, m.steps, position);
                            }
                            continue;
                        }
                        let s = if shade {
                            shader.sample(ray, m, shadows.surfaces[k].as_ref(), true, Some(shadows.of(k)))
                        } else {
                            let surface = shader.surface_given(ray, m, self.geometry, normals[k]);
                            shader.sample(ray, m, surface.as_ref(), false, None)
                        };
                        stats.primary_rays += 1;
                        stats.primary_steps += s.steps as u64;
                        if shade {
                            sums[(j - tile.y0) as usize * tw + (i - tile.x0) as usize] += s.color;
                        }
                        if aov {
                            out.put(i, j, &s, !self.geometry);
                        }
                    }
                }
            }
        }
        if !self.geometry {
            let scale = inv * inv;
            for (k, s) in sums.iter().enumerate() {
                let (i, j) = (tile.x0 + (k % tw) as u32, tile.y0 + (k / tw) as u32);
                out.put_color(i, j, *s * scale);
            }
        }
        shader.count(tracer.evaluations() - tracer_start);
        stats.evaluations = shader.evaluations() - shader_start;
        stats
    }

    /// The grid-averaged sample of pixel `(i, j)`. `centre`, when given, is
    /// the already traced centre sample (reused, not traced again).
    fn grid_pixel(
        &self,
        shader: &mut Shader<'_>,
        stats: &mut RenderStats,
        i: u32,
        j: u32,
        spp: u32,
        centre: Option<&PixelSample>,
    ) -> PixelSample {
        let inv = 1.0 / spp as f32;
        let mid = (spp % 2 == 1).then_some(spp / 2);
        let mut sum = Vec3::ZERO;
        let mut aov = centre.copied();
        for b in 0..spp {
            for a in 0..spp {
                let is_centre = mid == Some(a) && mid == Some(b);
                if is_centre {
                    if let Some(c) = centre {
                        sum += c.color;
                        continue;
                    }
                }
                let x = i as f32 + (a as f32 + 0.5) * inv;
                let y = j as f32 + (b as f32 + 0.5) * inv;
                let s = shader.primary(&self.camera.ray(x, y));
                stats.primary_rays += 1;
                stats.primary_steps += s.steps as u64;
                sum += s.color;
                if is_centre {
                    aov = Some(s);
                }
            }
        }
        let mut out = aov.unwrap_or_else(|| {
            let s = shader.probe(&self.camera.pixel_ray(i, j));
            stats.primary_rays += 1;
            stats.primary_steps += s.steps as u64;
            s
        });
        out.color = sum * (inv * inv);
        out
    }

    /// Supersamples the pixels of `tile` flagged in `mask`, replacing their
    /// colours in `color` (the band of the image that starts at pixel
    /// `base`); the other AOVs of the first pass are in `aovs`.
    fn refine_tile(&self, tile: &Tile, mask: &[bool], color: &mut [Vec3], base: usize, aovs: Aovs<'_>) -> RenderStats {
        let mut shader = self.shader();
        let mut stats = RenderStats { tiles: 1, ..RenderStats::default() };
        let w = self.opts.width;
        for j in tile.y0..tile.y0 + tile.h {
            for i in tile.x0..tile.x0 + tile.w {
                let idx = (j * w + i) as usize;
                if !mask[idx] {
                    continue;
                }
                stats.supersampled_pixels += 1;
                let centre = frame_sample(color[idx - base], aovs, idx);
                let s = self.grid_pixel(&mut shader, &mut stats, i, j, self.opts.spp, Some(&centre));
                color[idx - base] = s.color;
            }
        }
        stats.evaluations = shader.evaluations();
        stats
    }
}

/// The surfaces of a packet's hits, the visibilities of their lights (the
/// soft shadows traced in packets, [`PacketTracer::soft_shadows`], the
/// others one at a time), their ambient occlusion (the field at the
/// sample points eight at a time, [`PacketTracer::eval_points`]) and the
/// colours their mirrors reflect (the mirror rays in packets,
/// [`PacketTracer::trace_anywhere`], and what they meet lit with the rest),
/// for [`Shader::sample`].
#[derive(Default)]
struct PacketShadows {
    surfaces: Vec<Option<Surface>>,
    /// Per ray, its range of `vis`.
    ranges: Vec<(usize, usize)>,
    vis: Vec<f32>,
    /// The unshadowed term of each light of `vis`.
    direct: Vec<Vec3>,
    /// Scratch: the soft shadow rays of the packet and where their
    /// visibilities go, light by light (`by_light`: per light, its rays and
    /// slots, in pixel order), so that the rays marched side by side go the
    /// same way and pass the same objects.
    by_light: Vec<Vec<(ShadowRay, f32, usize)>>,
    soft: Vec<(ShadowRay, f32)>,
    slots: Vec<usize>,
    soft_vis: Vec<f32>,
    /// Per ray its ambient occlusion, from the field at `points`.
    ao: Vec<f32>,
    points: Vec<Vec3>,
    values: Vec<f32>,
    /// The mirror reflections of the packet's reflective hits: per ray
    /// the index of its entry in `bounces`, whose hits' lights and
    /// occlusion are traced with those of the primary hits.
    reflection_of: Vec<Option<usize>>,
    bounces: Vec<Bounce>,
    reflected: Vec<Vec3>,
    /// The mirror rays and their footprints (those of `bounces`, in
    /// order); scratch: their marches and normals.
    bounce_rays: Vec<Ray>,
    bounce_footprints: Vec<Footprint>,
    bounce_marches: Vec<March>,
    bounce_normals: Vec<Vec3>,
}

/// What a primary hit's mirror ray ([`Shader::primary_reflection`]) meets,
/// with its range of `vis` as for the primary hits.
struct Bounce {
    hit: Option<Surface>,
    range: (usize, usize),
    ao: f32,
}

impl PacketShadows {
    /// `normals` as from [`PacketTracer::normals`].
    fn trace(
        &mut self,
        shader: &mut Shader<'_>,
        tracer: &mut PacketTracer<'_>,
        rays: &[Ray],
        marches: &[March],
        normals: &[Vec3],
    ) {
        let mode = shader.settings().shadows;
        let soft = matches!(mode, ShadowMode::SoftClassic | ShadowMode::SoftImproved);
        self.surfaces.clear();
        self.ranges.clear();
        self.vis.clear();
        self.direct.clear();
        self.soft.clear();
        self.slots.clear();
        self.by_light.iter_mut().for_each(Vec::clear);
        self.points.clear();
        self.reflection_of.clear();
        self.bounces.clear();
        self.bounce_rays.clear();
        self.bounce_footprints.clear();
        for ((ray, m), &n) in rays.iter().zip(marches).zip(normals) {
            let s = shader.surface_given(ray, m, false, n);
            let start = self.vis.len();
            if let Some(s) = &s {
                shader.occlusion_points(s, &mut self.points);
                self.lights_of(shader, ray, s, soft);
            }
            self.reflection_of.push(s.as_ref().and_then(|s| shader.primary_reflection(ray, s)).map(
                |(ray, footprint)| {
                    self.bounce_rays.push(ray);
                    self.bounce_footprints.push(footprint);
                    self.bounces.push(Bounce { hit: None, range: (0, 0), ao: 1.0 });
                    self.bounces.len() - 1
                },
            ));
            self.surfaces.push(s);
            self.ranges.push((start, self.vis.len()));
        }
        // The mirror rays, eight at a time where the field allows (one at a
        // time otherwise); the lights and occlusion of what they meet go
        // with the primary hits'.
        let mut bounces = std::mem::take(&mut self.bounces);
        let params = shader.primary_params();
        let packed = !bounces.is_empty()
            && tracer.trace_anywhere(&self.bounce_rays, &params, &self.bounce_footprints, &mut self.bounce_marches);
        if packed {
            packet_normals(shader, tracer, &self.bounce_rays, &self.bounce_marches, &mut self.bounce_normals);
        }
        for (i, b) in bounces.iter_mut().enumerate() {
            let ray = self.bounce_rays[i];
            let hit = if packed {
                shader.surface_given(&ray, &self.bounce_marches[i], false, self.bounce_normals[i])
            } else {
                shader.intersect(&ray, self.bounce_footprints[i]).1
            };
            let start = self.vis.len();
            if let Some(h) = &hit {
                shader.occlusion_points(h, &mut self.points);
                self.lights_of(shader, &ray, h, soft);
            }
            (b.hit, b.range) = (hit, (start, self.vis.len()));
        }
        for (sray, k, slot) in self.by_light.iter().flatten() {
            self.soft.push((*sray, *k));
            self.slots.push(*slot);
        }
        if !self.soft.is_empty() {
            tracer.soft_shadows(shader.field(), &self.soft, mode == ShadowMode::SoftImproved, &mut self.soft_vis);
            for (&slot, &v) in self.slots.iter().zip(&self.soft_vis) {
                self.vis[slot] = v;
            }
        }
        if !tracer.eval_points(&self.points, &mut self.values) {
            let field = shader.field();
            self.values.extend(self.points.iter().map(|&q| field.value(q)));
        }
        let mut values = self.values.iter().copied();
        self.ao.clear();
        for s in &self.surfaces {
            self.ao.push(s.as_ref().map_or(1.0, |s| shader.occlusion_from(s, &mut values)));
        }
        for b in &mut bounces {
            b.ao = b.hit.as_ref().map_or(1.0, |h| shader.occlusion_from(h, &mut values));
        }
        self.reflected.clear();
        for (i, b) in bounces.iter().enumerate() {
            let (a, e) = b.range;
            let traced = Traced { vis: &self.vis[a..e], direct: &self.direct[a..e], ao: b.ao, reflected: None };
            let (ray, footprint) = (&self.bounce_rays[i], self.bounce_footprints[i]);
            let bounces = shader.settings().max_bounces - 1;
            self.reflected.push(shader.reflected(ray, footprint, b.hit.as_ref(), bounces, Some(traced)));
        }
        self.bounces = bounces;
    }

    /// Queues the shadow rays of the lights at surface `s` seen along
    /// `ray`: soft ones for [`PacketTracer::soft_shadows`], others traced
    /// at once.
    fn lights_of(&mut self, shader: &mut Shader<'_>, ray: &Ray, s: &Surface, soft: bool) {
        let mode = shader.settings().shadows;
        for (light, prepared) in shader.lights().iter().enumerate() {
            let Some((direct, sray)) = shader.light_at(prepared, ray, s) else {
                continue;
            };
            self.direct.push(direct);
            match prepared.k {
                Some(k) if soft => {
                    if self.by_light.len() <= light {
                        self.by_light.resize_with(light + 1, Vec::new);
                    }
                    self.by_light[light].push((sray, k, self.vis.len()));
                    self.vis.push(f32::NAN);
                }
                _ => self.vis.push(visibility(shader.field(), &sray, mode, prepared.k)),
            }
        }
    }

    /// The visibilities of ray `k`'s lights.
    fn of(&self, k: usize) -> Traced<'_> {
        let (a, b) = self.ranges[k];
        let reflected = self.reflection_of[k].map(|i| self.reflected[i]);
        Traced { vis: &self.vis[a..b], direct: &self.direct[a..b], ao: self.ao[k], reflected }
    }
}

/// What the packet engine's tiles of one worker reuse: the shader and the
/// marcher with their scratch, and the buffers of a packet's rays.
struct PacketScratch<'j> {
    shader: Shader<'j>,
    tracer: PacketTracer<'j>,
    shadows: PacketShadows,
    rays: Vec<Ray>,
    marches: Vec<March>,
    normals: Vec<Vec3>,
    /// The tile's candidates, for its sub-tiles.
    within: Vec<u32>,
}

impl<'j> PacketScratch<'j> {
    fn new(job: &'j Job<'_>) -> PacketScratch<'j> {
        let n = (PACKET_TILE * PACKET_TILE) as usize;
        PacketScratch {
            shader: job.shader(),
            tracer: PacketTracer::new(&job.prepared),
            shadows: PacketShadows::default(),
            rays: Vec::with_capacity(n),
            marches: Vec::with_capacity(n),
            normals: Vec::with_capacity(n),
            within: Vec::new(),
        }
    }
}

/// The normals at the hits of `marches` for [`Shader::surface_given`]:
/// the packet marcher's central differences, or NaN (the shader finds them)
/// for other methods.
fn packet_normals(
    shader: &Shader<'_>,
    tracer: &mut PacketTracer<'_>,
    rays: &[Ray],
    marches: &[March],
    out: &mut Vec<Vec3>,
) {
    match shader.settings().normal {
        NormalMethod::Central { delta } => tracer.normals(rays, marches, delta, out),
        NormalMethod::Tetrahedron { .. } => {
            out.clear();
            out.resize(rays.len(), Vec3::NAN);
        }
    }
}

/// The first pass's depth, normal, steps, position and material.
type Aovs<'a> = (&'a [f32], &'a [Vec3], &'a [u32], &'a [Vec3], &'a [Vec3]);

/// The sample of pixel `i` from its colour and the frame's other channels.
fn frame_sample(color: Vec3, (depth, normal, steps, position, material): Aovs<'_>, i: usize) -> PixelSample {
    PixelSample {
        color,
        depth: depth[i],
        normal: normal[i],
        steps: steps[i],
        position: position[i],
        albedo: material[i],
    }
}

/// A [`Frame`]'s channels written by many tasks at once, each through the
/// [`TileOut`] of its own tile; a channel the frame does not store has no
/// pixels, and writes to it are skipped.
struct SharedFrame<'f> {
    width: u32,
    height: u32,
    color: Channel<Vec3>,
    depth: Channel<f32>,
    normal: Channel<Vec3>,
    steps: Channel<u32>,
    position: Channel<Vec3>,
    material: Channel<Vec3>,
    _frame: std::marker::PhantomData<&'f mut Frame>,
}

/// A channel's buffer, or null when the frame does not store it.
struct Channel<T>(*mut T);

impl<T: Copy> Channel<T> {
    fn of(v: &mut [T]) -> Channel<T> {
        Channel(if v.is_empty() { std::ptr::null_mut() } else { v.as_mut_ptr() })
    }

    /// Stores `v` at index `k`, if the channel is stored.
    ///
    /// # Safety
    /// `k` is a pixel of the frame that no other thread reads or writes.
    #[inline(always)]
    unsafe fn set(&self, k: usize, v: T) {
        if !self.0.is_null() {
            // SAFETY: a stored channel has a value for every pixel, and
            // the caller owns pixel `k`.
            unsafe { self.0.add(k).write(v) };
        }
    }

    /// Stores `v` at indices `start..start + len`, if the channel is stored.
    ///
    /// # Safety
    /// Those are pixels of the frame that no other thread reads or writes.
    #[inline(always)]
    unsafe fn fill(&self, start: usize, len: usize, v: T) {
        if !self.0.is_null() {
            // SAFETY: as for `set`, for each of the pixels.
            unsafe { std::slice::from_raw_parts_mut(self.0.add(start), len) }.fill(v);
        }
    }
}

// SAFETY: the channels are plain values; each pixel is written by one
// thread only (see `SharedFrame::tile`), and the frame is borrowed
// exclusively for as long as the `SharedFrame` lives.
unsafe impl Sync for SharedFrame<'_> {}

impl<'f> SharedFrame<'f> {
    fn new(frame: &'f mut Frame) -> SharedFrame<'f> {
        let n = frame.width as usize * frame.height as usize;
        for len in [frame.color.len(), frame.depth.len(), frame.normal.len()].into_iter().chain([
            frame.steps.len(),
            frame.position.len(),
            frame.material.len(),
        ]) {
            assert!(len == 0 || len == n, "a channel of {len} values in a frame of {n} pixels");
        }
        SharedFrame {
            width: frame.width,
            height: frame.height,
            color: Channel::of(&mut frame.color),
            depth: Channel::of(&mut frame.depth),
            normal: Channel::of(&mut frame.normal),
            steps: Channel::of(&mut frame.steps),
            position: Channel::of(&mut frame.position),
            material: Channel::of(&mut frame.material),
            _frame: std::marker::PhantomData,
        }
    }

    /// The writer of the pixels of `tile`, which must lie in the frame.
    ///
    /// # Safety
    /// While it lives, no other `TileOut` of this frame may cover any of
    /// its pixels.
    unsafe fn tile(&self, tile: &Tile) -> TileOut<'_> {
        let (x1, y1) = (tile.x0 + tile.w, tile.y0 + tile.h);
        assert!(x1 <= self.width && y1 <= self.height, "tile {tile:?} outside the frame");
        TileOut { frame: self, x0: tile.x0, x1, y0: tile.y0, y1 }
    }
}

/// The pixels of one tile of a [`SharedFrame`], the only ones it writes.
struct TileOut<'s> {
    frame: &'s SharedFrame<'s>,
    x0: u32,
    x1: u32,
    y0: u32,
    y1: u32,
}

impl TileOut<'_> {
    /// The frame's index of pixel `(i, j)`, which must be in the tile.
    #[inline(always)]
    fn index(&self, i: u32, j: u32) -> usize {
        assert!(
            (self.x0..self.x1).contains(&i) && (self.y0..self.y1).contains(&j),
            "pixel ({i}, {j}) outside the tile"
        );
        j as usize * self.frame.width as usize + i as usize
    }

    /// Unshaded misses at pixels `xs` of row `j`: what [`TileOut::put`]
    /// would write, leaving alone the channels whose zeros from the
    /// allocator are already right.
    fn put_misses(&mut self, j: u32, xs: std::ops::Range<u32>) {
        debug_assert!(MISS.normal == Vec3::ZERO && MISS.steps == 0);
        if xs.is_empty() {
            return;
        }
        let (start, _) = (self.index(xs.start, j), self.index(xs.end - 1, j));
        let f = self.frame;
        // SAFETY: the pixels of `xs` are the tile's (checked above).
        unsafe {
            f.depth.fill(start, xs.len(), MISS.depth);
            f.position.fill(start, xs.len(), MISS.position);
        }
    }

    /// An unshaded miss after `steps` steps at pixel `(i, j)`: what
    /// [`TileOut::put`] would write, leaving alone the normal, whose zero
    /// from the allocator is already right.
    fn put_miss(&mut self, i: u32, j: u32, steps: u32) {
        debug_assert!(MISS.normal == Vec3::ZERO);
        let (k, f) = (self.index(i, j), self.frame);
        // SAFETY: pixel `k` is the tile's.
        unsafe {
            f.depth.set(k, MISS.depth);
            f.steps.set(k, steps);
            f.position.set(k, MISS.position);
        }
    }

    /// An unshaded hit at pixel `(i, j)`: what [`TileOut::put`] would write.
    fn put_geometry(&mut self, i: u32, j: u32, depth: f32, normal: Vec3, steps: u32, position: Vec3) {
        let (k, f) = (self.index(i, j), self.frame);
        // SAFETY: pixel `k` is the tile's.
        unsafe {
            f.depth.set(k, depth);
            f.normal.set(k, normal);
            f.steps.set(k, steps);
            f.position.set(k, position);
        }
    }

    /// The colour of pixel `(i, j)`.
    fn put_color(&mut self, i: u32, j: u32, color: Vec3) {
        let k = self.index(i, j);
        // SAFETY: pixel `k` is the tile's.
        unsafe { self.frame.color.set(k, color) };
    }

    /// Stores sample `s` at pixel `(i, j)`; colour and material only if
    /// `shaded`.
    #[inline]
    fn put(&mut self, i: u32, j: u32, s: &PixelSample, shaded: bool) {
        self.put_geometry(i, j, s.depth, s.normal, s.steps, s.position);
        if shaded {
            let k = self.index(i, j);
            // SAFETY: pixel `k` is the tile's.
            unsafe {
                self.frame.color.set(k, s.color);
                self.frame.material.set(k, s.albedo);
            }
        }
    }
}

/// The tiles of band `band` (rows `band·TILE_SIZE ..`), left to right.
fn band_tiles(band: u32, width: u32, height: u32) -> impl Iterator<Item = Tile> {
    let y0 = band * TILE_SIZE;
    (0..width).step_by(TILE_SIZE as usize).map(move |x0| Tile {
        x0,
        y0,
        w: TILE_SIZE.min(width - x0),
        h: TILE_SIZE.min(height - y0),
    })
}

const MISS: PixelSample = PixelSample {
    color: Vec3::ZERO,
    depth: f32::INFINITY,
    normal: Vec3::ZERO,
    steps: 0,
    position: Vec3::INFINITY,
    albedo: Vec3::ZERO,
};

/// Pixels that differ from one of their 8 neighbours enough to need
/// supersampling: hit against miss, a neighbour's hit point more than about
/// 15° off this pixel's tangent plane (an occlusion edge), normals more than
/// about 25° apart, albedos or (roughly gamma-encoded) colours differing by
/// more than 5% in a channel.
pub fn edge_mask(pixels: &[PixelSample], width: u32, height: u32) -> Vec<bool> {
    edge_mask_by(|i| pixels[i], width, height)
}

/// [`edge_mask`] of a frame's pixels.
fn edge_mask_of(frame: &Frame) -> Vec<bool> {
    let aovs = (&frame.depth[..], &frame.normal[..], &frame.steps[..], &frame.position[..], &frame.material[..]);
    edge_mask_by(|i| frame_sample(frame.color[i], aovs, i), frame.width, frame.height)
}

fn edge_mask_by(pixel: impl Fn(usize) -> PixelSample, width: u32, height: u32) -> Vec<bool> {
    let (w, h) = (width as i64, height as i64);
    let differs = |a: &PixelSample, b: &PixelSample| -> bool {
        let (ha, hb) = (a.depth.is_finite(), b.depth.is_finite());
        if ha != hb {
            return true;
        }
        let perceptual = |c: Vec3| c.max(Vec3::ZERO).powf(1.0 / 2.2);
        if (perceptual(a.color) - perceptual(b.color)).abs().max_element() > 0.05 {
            return true;
        }
        if !ha {
            return false;
        }
        // A step off the tangent plane is an occlusion edge; a depth ratio
        // would flag every pixel of a ground plane near the horizon.
        let step = b.position - a.position;
        a.normal.dot(step).abs() > 0.25 * step.length()
            || a.normal.dot(b.normal) < 0.9
            || (a.albedo - b.albedo).abs().max_element() > 0.04
    };
    let mut mask = vec![false; (width as usize) * (height as usize)];
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            'n: for dy in -1..=1i64 {
                for dx in -1..=1i64 {
                    let (nx, ny) = (x + dx, y + dy);
                    if (dx, dy) == (0, 0) || nx < 0 || ny < 0 || nx >= w || ny >= h {
                        continue;
                    }
                    if differs(&pixel(i), &pixel((ny * w + nx) as usize)) {
                        mask[i] = true;
                        break 'n;
                    }
                }
            }
        }
    }
    mask
}

/// A zeroed frame channel of `n` values if `stored`, else an empty one.
/// Large buffers come straight from the kernel untouched (the allocator
/// maps fresh zero pages); [`huge_page_span`] and [`advise_huge_pages`]
/// then mark those the render writes for transparent huge pages before
/// their first write: filling a 1024² frame otherwise takes thousands of
/// 4 KiB page faults, which cost more than tracing the rays of a simple
/// scene.
///
/// A buffer of at least [`FRESH_MAP`] bytes asks for more capacity than
/// that, so that glibc maps it fresh every time. Its mapping threshold
/// moves up to the size of the largest mapped block freed (up to 32 MiB),
/// so from the second frame of a process on, channels of a few MiB came
/// from the heap, where `calloc` must clear them with `memset`: all six
/// channels, the four a geometry render writes and the two it leaves
/// alone. That tripled the cost of an empty 1024² frame (8 → 22 ms on 1
/// thread). The capacity beyond `n` is address space only, never touched
/// (elsewhere than glibc it is merely unused).
fn channel_buffer<T: bytemuck::Zeroable>(stored: bool, n: usize) -> Vec<T> {
    if !stored {
        return Vec::new();
    }
    let size = std::mem::size_of::<T>().max(1);
    let v: Vec<T> = if n * size >= FRESH_MAP {
        let mut v = bytemuck::zeroed_vec(n.max(MAPPED_ALWAYS.div_ceil(size)));
        v.truncate(n);
        v
    } else {
        bytemuck::zeroed_vec(n)
    };
    debug_assert_eq!(v.len(), n);
    v
}

/// The address and length in bytes of `v`'s allocation, for
/// [`advise_huge_pages`] (as integers, to cross threads).
#[cfg(target_os = "linux")]
fn huge_page_span<T>(v: &Vec<T>) -> (usize, usize) {
    (v.as_ptr() as usize, v.capacity() * std::mem::size_of::<T>())
}

/// Channels of at least this many bytes get [`MAPPED_ALWAYS`] of capacity.
const FRESH_MAP: usize = 1 << 20;

/// A block above glibc's largest mapping threshold (32 MiB), which glibc
/// always maps (and unmaps when freed) instead of taking from the heap.
/// With glibc's 16-byte chunk header the mapping is 34 MiB, a whole
/// number of 2 MiB pages, which Linux places on a 2 MiB boundary.
const MAPPED_ALWAYS: usize = (34 << 20) - (4 << 10);

/// Asks for transparent huge pages on the 2 MiB pages inside the
/// allocation `[ptr, ptr + len)`; only advice, so failure is harmless.
///
/// A block that starts 16 bytes into a 2 MiB boundary (a fresh mapping
/// from glibc, see [`MAPPED_ALWAYS`]) has its first 2 MiB page counted
/// too: the bytes before `ptr` are the allocator's header of this block,
/// in the same, already mapped 4 KiB page. Writing that header has already
/// put a small page there, so the first 2 MiB would be faulted in 4 KiB
/// at a time (512 faults a channel); it is collapsed into a huge page
/// at once instead.
#[cfg(target_os = "linux")]
fn advise_huge_pages(ptr: usize, len: usize) {
    const HUGE: usize = 2 << 20;
    const PAGE: usize = 4 << 10;
    // Linux's MADV_COLLAPSE (6.1 and later; older kernels refuse it).
    const MADV_COLLAPSE: libc::c_int = 25;
    let floor = ptr / HUGE * HUGE;
    let head = ptr - floor < PAGE;
    let start = if head { floor } else { ptr.next_multiple_of(HUGE) };
    let end = (ptr + len) / HUGE * HUGE;
    if end > start {
        // SAFETY: the range lies inside one live mapping, that of the
        // caller's allocation (and, for `head`, the page of its header);
        // these calls change how it is backed, not its contents.
        unsafe {
            libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
            if head {
                libc::madvise(start as *mut libc::c_void, HUGE, MADV_COLLAPSE);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tiles written from threads at once each fill exactly their own
    /// pixels, of the stored channels only.
    #[test]
    fn shared_frame_tiles_write_their_own_pixels() {
        let (w, h) = (37u32, 23u32);
        let n = (w * h) as usize;
        let mut frame = Frame {
            width: w,
            height: h,
            color: channel_buffer(true, n),
            depth: channel_buffer(true, n),
            steps: channel_buffer(true, n),
            ..Frame::default()
        };
        let tiles: Vec<Tile> = (0..h.div_ceil(8))
            .flat_map(|b| {
                (0..w).step_by(8).map(move |x0| Tile { x0, y0: b * 8, w: 8.min(w - x0), h: 8.min(h - b * 8) })
            })
            .collect();
        let shared = SharedFrame::new(&mut frame);
        std::thread::scope(|s| {
            for (id, tile) in tiles.iter().enumerate() {
                let shared = &shared;
                s.spawn(move || {
                    // SAFETY: one writer a tile, and the tiles do not overlap.
                    let mut out = unsafe { shared.tile(tile) };
                    for j in tile.y0..tile.y0 + tile.h {
                        out.put_misses(j, tile.x0..tile.x0 + tile.w);
                        for i in tile.x0..tile.x0 + tile.w {
                            out.put_color(i, j, Vec3::splat(id as f32));
                            out.put_miss(i, j, id as u32);
                        }
                    }
                });
            }
        });
        for (id, t) in tiles.iter().enumerate() {
            for j in t.y0..t.y0 + t.h {
                for i in t.x0..t.x0 + t.w {
                    let k = frame.index(i, j);
                    assert_eq!((frame.color[k], frame.steps[k]), (Vec3::splat(id as f32), id as u32));
                    assert_eq!(frame.depth[k], f32::INFINITY);
                }
            }
        }
        assert!(frame.normal.is_empty() && frame.position.is_empty() && frame.material.is_empty());
    }

    #[test]
    #[should_panic(expected = "outside the tile")]
    fn a_tile_cannot_write_past_its_pixels() {
        let mut frame = Frame { width: 16, height: 16, depth: channel_buffer(true, 256), ..Frame::default() };
        let shared = SharedFrame::new(&mut frame);
        // SAFETY: the only writer.
        let mut out = unsafe { shared.tile(&Tile { x0: 0, y0: 0, w: 8, h: 8 }) };
        out.put_miss(8, 0, 1);
    }

    /// Channels of every size come back zeroed and of the asked length,
    /// also when a large block was just freed (which glibc would otherwise
    /// hand out again from its heap) and when the previous one was written.
    #[test]
    fn frame_buffers_are_zeroed_at_every_size() {
        for n in [0, 1, 1000, (1 << 20) / 12, (1 << 20) / 12 + 1, 1 << 20, 3 << 20] {
            for _ in 0..2 {
                let mut v: Vec<Vec3> = channel_buffer(true, n);
                #[cfg(target_os = "linux")]
                {
                    let (start, len) = huge_page_span(&v);
                    advise_huge_pages(start, len);
                }
                assert_eq!(v.len(), n);
                assert!(v.iter().all(|&x| x == Vec3::ZERO), "n = {n}");
                if n * 12 >= FRESH_MAP {
                    assert!(v.capacity() * 12 >= MAPPED_ALWAYS, "n = {n}: capacity {}", v.capacity());
                }
                v.fill(Vec3::ONE);
            }
            let d: Vec<f32> = channel_buffer(true, n);
            assert!(d.len() == n && d.iter().all(|&x| x == 0.0));
            assert!(channel_buffer::<u32>(false, n).is_empty());
        }
    }
}
