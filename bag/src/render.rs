//! Pictures of a scan (`magscan render`): the stomach's vertices from two or three orthographic views,
//! seen and unseen in two colours, with the capsule's and the magnet's paths.
//!
//! A [`Scene`] is what is drawn; [`scene_from_bag`] reads one from a bag, `magscan render --trace`
//! builds one by replaying a `magscan eval --trace` CSV through `sim_core`'s coverage, and
//! [`write_png`] draws it.
//!
//! From a bag (its first episode, as `magscan compare` picks it): the vertices and their seen state
//! are the episode's last `/coverage/map` cloud (sensor_msgs/PointCloud2, one point per vertex in
//! coverage index order, rgb blue = seen, red = unseen, as sim_node publishes it); the paths are
//! `/capsule/odom` and `/magnet/pose` within the episode. The episode is `/episode`'s first one
//! (start to end), or without `/episode` everything up to the first map whose seen count drops (a
//! reset). A bag recorded in a namespace (`/ns/coverage/map`) is read the same way: the first
//! `/coverage/map` topic seen picks the namespace.
//!
//! Views (REP-103 world frame, z up; patient supine: y head-foot, fundus at +y): `top` = x-y seen
//! from +z, `side` = y-z seen from +x, `front` = x-z seen from −y. Vertices are drawn far to near,
//! so each view shows the wall nearest the viewer. Axes in mm, equal aspect in every view.

use std::path::{Path, PathBuf};

use magscan_msgs::geometry_msgs::PoseStamped;
use magscan_msgs::nav_msgs::Odometry;
use magscan_msgs::sensor_msgs::{PointCloud2, PointField};
use magscan_msgs::{topics, Episode, RosMessage};

use crate::{BagError, BagReader};

/// Colour of seen vertices (RGB): blue, as on `/coverage/map`.
pub const SEEN_RGB: [u8; 3] = [30, 100, 230];
/// Colour of unseen vertices (RGB): red, as on `/coverage/map`.
pub const UNSEEN_RGB: [u8; 3] = [220, 35, 35];
/// Colour of the capsule's path (RGB): amber.
pub const CAPSULE_RGB: [u8; 3] = [255, 180, 0];
/// Colour of the magnet's path (RGB): green.
pub const MAGNET_RGB: [u8; 3] = [0, 150, 60];

/// `/coverage/map`'s packed rgb of a seen vertex (sim_node: blue).
pub const MAP_SEEN: u32 = 0x0000_00ff;
/// `/coverage/map`'s packed rgb of an unseen vertex (sim_node: red).
pub const MAP_UNSEEN: u32 = 0x00ff_0000;

/// What a picture shows. Positions in metres, world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Shown in the title: the bag's name or the trace file's.
    pub name: String,
    /// The stomach's vertices (coverage index order).
    pub vertices: Vec<[f64; 3]>,
    /// Seen flag of each vertex.
    pub seen: Vec<bool>,
    /// Time of the seen state, s since the episode start.
    pub time_s: f64,
    /// Capsule centre, in time order.
    pub capsule: Vec<[f64; 3]>,
    /// Magnet (EPM) centre, in time order.
    pub magnet: Vec<[f64; 3]>,
}

impl Scene {
    /// Number of seen vertices.
    pub fn seen_count(&self) -> usize {
        self.seen.iter().filter(|&&s| s).count()
    }

    /// Coverage, percent of the vertices seen.
    pub fn coverage_pct(&self) -> f64 {
        if self.seen.is_empty() {
            0.0
        } else {
            100.0 * self.seen_count() as f64 / self.seen.len() as f64
        }
    }
}

/// One orthographic view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    /// x-y, seen from +z (anterior).
    Top,
    /// y-z, seen from +x.
    Side,
    /// x-z, seen from −y (from the feet).
    Front,
}

impl View {
    /// The view's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            View::Top => "top",
            View::Side => "side",
            View::Front => "front",
        }
    }

    /// (horizontal axis, vertical axis, depth axis) indices, and whether larger depth is nearer.
    fn axes(self) -> (usize, usize, usize, bool) {
        match self {
            View::Top => (0, 1, 2, true),
            View::Side => (1, 2, 0, true),
            View::Front => (0, 2, 1, false),
        }
    }

    fn caption(self) -> &'static str {
        match self {
            View::Top => "top: x-y, seen from +z",
            View::Side => "side: y-z, seen from +x",
            View::Front => "front: x-z, seen from -y",
        }
    }
}

/// `magscan render`'s default views.
pub const DEFAULT_VIEWS: &str = "top,side,front";

/// Parse `--views top,side,front`: two or three different views.
pub fn parse_views(text: &str) -> Result<Vec<View>, RenderError> {
    let mut views = Vec::new();
    for s in text.split(',') {
        let v = match s.trim() {
            "top" => View::Top,
            "side" => View::Side,
            "front" => View::Front,
            other => return Err(RenderError::UnknownView(other.to_string())),
        };
        if views.contains(&v) {
            return Err(RenderError::ViewTwice(v.name()));
        }
        views.push(v);
    }
    if views.len() < 2 {
        return Err(RenderError::TooFewViews(text.to_string()));
    }
    Ok(views)
}

/// The size (pixels) of a picture with `views` views side by side.
pub fn image_size(views: usize) -> (u32, u32) {
    (PANEL_W * views as u32, HEADER_H + PANEL_H)
}

const PANEL_W: u32 = 520;
const PANEL_H: u32 = 560;
const HEADER_H: u32 = 76;

/// Why no picture was made (the views, the output file, the bag or the drawing).
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// A `--views` entry that is not a view.
    #[error("--views: unknown view {0:?} (use top, side, front)")]
    UnknownView(String),
    /// A view listed twice in `--views`.
    #[error("--views: {0} is listed twice")]
    ViewTwice(&'static str),
    /// Fewer than two views in `--views`.
    #[error("--views {0:?}: give two or three views (top, side, front)")]
    TooFewViews(String),
    /// The output is not named `*.png`.
    #[error("{}: the picture is a PNG; name it FILE.png", .0.display())]
    NotPng(PathBuf),
    /// The output exists already.
    #[error("{} already exists; not overwriting it", .0.display())]
    Exists(PathBuf),
    /// Moving the finished picture into place failed.
    #[error("{}: {error}", path.display())]
    Io {
        /// The PNG.
        path: PathBuf,
        /// Why (not the `source`: the message already includes it).
        error: std::io::Error,
    },
    /// Drawing the picture failed.
    #[error("{}: {message}", path.display())]
    Draw {
        /// The PNG being drawn.
        path: PathBuf,
        /// The drawing error.
        message: String,
    },
    /// The scene has no finite position to frame a view on.
    #[error("{}: nothing to draw (no finite positions)", .0.display())]
    NothingToDraw(PathBuf),
    /// Reading the bag failed.
    #[error(transparent)]
    Bag(#[from] BagError),
    /// Topics the picture needs are not in the bag (or not in its first episode).
    #[error("{bag}: no {missing} messages{where_} (a picture needs /coverage/map, /capsule/odom and /magnet/pose)")]
    Missing {
        /// Bag.
        bag: String,
        /// The missing topics, comma-separated.
        missing: String,
        /// " in the first episode" when the topics exist but not there.
        where_: &'static str,
    },
    /// A message did not decode.
    #[error("{bag}: {topic} message {index}: {message}")]
    Decode {
        /// Bag.
        bag: String,
        /// Topic.
        topic: String,
        /// Message number on the topic.
        index: usize,
        /// Decoder error.
        message: String,
    },
    /// A `/coverage/map` cloud is not the layout sim_node publishes.
    #[error("{bag}: {topic} at {stamp_s:.1} s: {error}")]
    Cloud {
        /// Bag.
        bag: String,
        /// Topic.
        topic: String,
        /// The cloud's stamp, s.
        stamp_s: f64,
        /// What is wrong (not the `source`: the message already includes it).
        error: MapError,
    },
}

/// Why a `/coverage/map` cloud is not the layout sim_node publishes ([`read_map`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MapError {
    /// A field the picture needs is missing.
    #[error("no {0:?} field")]
    NoField(&'static str),
    /// A field is not one 4-byte value inside the point.
    #[error("field {0:?} is not one 4-byte value inside the point")]
    BadField(&'static str),
    /// Fewer data bytes than the points need (or a zero point step).
    #[error("{len} bytes of data for {points} points of {step} bytes")]
    ShortData {
        /// Bytes of data.
        len: usize,
        /// Points (width × height).
        points: usize,
        /// Bytes per point.
        step: usize,
    },
    /// A point neither blue nor red.
    #[error("point {index} has colour {rgb:06x}, neither blue (seen) nor red (unseen)")]
    Colour {
        /// The point.
        index: usize,
        /// Its packed 0xRRGGBB colour.
        rgb: u32,
    },
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Map,
    Odom,
    Magnet,
    Episode,
}

/// (kind, topic suffix) of every topic read, from the topic table.
fn kinds() -> [(Kind, String); 4] {
    [
        (Kind::Map, format!("/{}", topics::COVERAGE_MAP.name())),
        (Kind::Odom, format!("/{}", topics::ODOM.name())),
        (Kind::Magnet, format!("/{}", topics::MAGNET_POSE.name())),
        (Kind::Episode, format!("/{}", topics::EPISODE.name())),
    ]
}

/// The picture of a bag's first episode (see the module docs for what is read).
pub fn scene_from_bag(path: &Path) -> Result<Scene, RenderError> {
    let reader = BagReader::open(path)?;
    let bag = reader.name();
    let kinds = kinds();
    // (namespace, kind, topic, data) of every message read, in file order.
    let mut raw: Vec<(String, Kind, String, Vec<u8>)> = Vec::new();
    let mut namespace: Option<String> = None;
    reader.for_each_message(None, |m| {
        let Some((kind, suffix)) = kinds.iter().find(|(_, s)| m.topic.ends_with(s.as_str())) else { return };
        let ns = &m.topic[..m.topic.len() - suffix.len()];
        if !(ns.is_empty() || ns.starts_with('/')) {
            return;
        }
        if *kind == Kind::Map && namespace.is_none() {
            namespace = Some(ns.to_string());
        }
        raw.push((ns.to_string(), *kind, m.topic, m.data));
    })?;
    let ns = namespace.unwrap_or_default();
    let (raw, ns_ref) = (&raw, &ns);
    let of = move |kind: Kind| raw.iter().filter(move |(n, k, _, _)| n == ns_ref && *k == kind);
    let missing: Vec<String> =
        [Kind::Map, Kind::Odom, Kind::Magnet].iter().filter(|&&k| of(k).next().is_none()).map(|&k| format!("{ns}{}", suffix(&kinds, k))).collect();
    if !missing.is_empty() {
        return Err(RenderError::Missing { bag, missing: missing.join(", "), where_: "" });
    }
    let decode_all = |kind: Kind| -> Result<Vec<(String, Vec<u8>)>, RenderError> { Ok(of(kind).map(|(_, _, t, d)| (t.clone(), d.clone())).collect()) };
    fn decode<M: RosMessage>(bag: &str, items: &[(String, Vec<u8>)]) -> Result<Vec<M>, RenderError> {
        items
            .iter()
            .enumerate()
            .map(|(i, (topic, data))| M::from_cdr(data).map_err(|e| RenderError::Decode { bag: bag.to_string(), topic: topic.clone(), index: i, message: e.to_string() }))
            .collect()
    }
    let maps: Vec<PointCloud2> = decode(&bag, &decode_all(Kind::Map)?)?;
    let odoms: Vec<Odometry> = decode(&bag, &decode_all(Kind::Odom)?)?;
    let magnets: Vec<PoseStamped> = decode(&bag, &decode_all(Kind::Magnet)?)?;
    let episodes: Vec<Episode> = decode(&bag, &decode_all(Kind::Episode)?)?;
    let map_topic = format!("{ns}{}", suffix(&kinds, Kind::Map));

    // The first episode's window of stamps (ns), and its start.
    let first = episodes.iter().min_by_key(|e| e.index);
    let (start, mut end) = match first {
        Some(e) => {
            let end = episodes.iter().filter(|x| x.index == e.index).map(|x| x.end.to_nanos()).max().filter(|&t| t > 0);
            (Some(e.start.to_nanos()), end)
        }
        None => (None, None),
    };
    // The maps of the episode, in order, each with its seen flags.
    let mut last: Option<(i64, Vec<[f64; 3]>, Vec<bool>)> = None;
    for map in &maps {
        let stamp = map.header.stamp.to_nanos();
        if start.is_some_and(|s| stamp < s) || last.as_ref().is_some_and(|l| stamp <= l.0) {
            continue;
        }
        if end.is_some_and(|e| stamp > e) {
            break;
        }
        let (vertices, seen) = read_map(map).map_err(|error| RenderError::Cloud { bag: bag.clone(), topic: map_topic.clone(), stamp_s: stamp as f64 * 1e-9, error })?;
        if let Some(l) = &last {
            let count = |s: &[bool]| s.iter().filter(|&&x| x).count();
            if count(&seen) < count(&l.2) || vertices.len() != l.1.len() {
                end = Some(stamp - 1); // a reset: the next episode began
                break;
            }
        }
        last = Some((stamp, vertices, seen));
    }
    let Some((map_stamp, vertices, seen)) = last else {
        return Err(RenderError::Missing { bag, missing: map_topic, where_: " in the first episode" });
    };
    let start = start.unwrap_or_else(|| {
        let first_stamp = |s: Option<i64>| s.unwrap_or(i64::MAX);
        first_stamp(odoms.iter().map(|o| o.header.stamp.to_nanos()).min()).min(map_stamp).min(first_stamp(magnets.iter().map(|m| m.header.stamp.to_nanos()).min()))
    });
    let window = |stamps: Vec<(i64, [f64; 3])>| -> Vec<[f64; 3]> {
        let mut out = Vec::new();
        let mut last_stamp = i64::MIN;
        for (stamp, p) in stamps {
            if stamp < start || stamp <= last_stamp {
                continue; // before the episode, or a republished state
            }
            if end.is_some_and(|e| stamp > e) {
                break;
            }
            out.push(p);
            last_stamp = stamp;
        }
        out
    };
    let point = |p: &magscan_msgs::geometry_msgs::Point| [p.x, p.y, p.z];
    let capsule = window(odoms.iter().map(|o| (o.header.stamp.to_nanos(), point(&o.pose.pose.position))).collect());
    let magnet = window(magnets.iter().map(|m| (m.header.stamp.to_nanos(), point(&m.pose.position))).collect());
    let mut missing = Vec::new();
    if capsule.is_empty() {
        missing.push(format!("{ns}{}", suffix(&kinds, Kind::Odom)));
    }
    if magnet.is_empty() {
        missing.push(format!("{ns}{}", suffix(&kinds, Kind::Magnet)));
    }
    if !missing.is_empty() {
        return Err(RenderError::Missing { bag, missing: missing.join(", "), where_: " in the first episode" });
    }
    Ok(Scene { name: bag, vertices, seen, time_s: (map_stamp - start) as f64 * 1e-9, capsule, magnet })
}

fn suffix(kinds: &[(Kind, String)], kind: Kind) -> &str {
    kinds.iter().find(|(k, _)| *k == kind).map(|(_, s)| s.as_str()).unwrap_or_default()
}

/// Vertices and seen flags of a `/coverage/map` cloud: float32 x, y, z and a 4-byte rgb (packed
/// 0x00RRGGBB; [`MAP_SEEN`] blue or [`MAP_UNSEEN`] red, any other colour is refused).
pub fn read_map(cloud: &PointCloud2) -> Result<(Vec<[f64; 3]>, Vec<bool>), MapError> {
    let field = |name: &'static str| -> Result<usize, MapError> {
        let f = cloud.fields.iter().find(|f| f.name == name).ok_or(MapError::NoField(name))?;
        let ok = match name {
            "rgb" => matches!(f.datatype, PointField::FLOAT32 | PointField::UINT32 | PointField::INT32),
            _ => f.datatype == PointField::FLOAT32,
        };
        if !ok || f.count != 1 || f.offset as usize + 4 > cloud.point_step as usize {
            return Err(MapError::BadField(name));
        }
        Ok(f.offset as usize)
    };
    let offsets = [field("x")?, field("y")?, field("z")?, field("rgb")?];
    let n = cloud.width as usize * cloud.height as usize;
    let step = cloud.point_step as usize;
    if step == 0 || cloud.data.len() < n * step {
        return Err(MapError::ShortData { len: cloud.data.len(), points: n, step });
    }
    let word = |i: usize, off: usize| -> [u8; 4] {
        let b: [u8; 4] = cloud.data[i * step + off..i * step + off + 4].try_into().expect("4 bytes");
        b
    };
    let u32_of = |b: [u8; 4]| if cloud.is_bigendian { u32::from_be_bytes(b) } else { u32::from_le_bytes(b) };
    let mut vertices = Vec::with_capacity(n);
    let mut seen = Vec::with_capacity(n);
    for i in 0..n {
        let xyz = [0, 1, 2].map(|a| f32::from_bits(u32_of(word(i, offsets[a]))) as f64);
        let rgb = u32_of(word(i, offsets[3])) & 0x00ff_ffff;
        seen.push(match rgb {
            MAP_SEEN => true,
            MAP_UNSEEN => false,
            other => return Err(MapError::Colour { index: i, rgb: other }),
        });
        vertices.push(xyz);
    }
    Ok((vertices, seen))
}

/// Draw `scene` from `views` into the PNG `path` ([`image_size`] pixels). Never overwrites: refuses
/// if `path` exists, and writes a temporary file beside it that is moved into place only when
/// complete, so an interrupted run leaves no partial picture.
pub fn write_png(path: &Path, scene: &Scene, views: &[View]) -> Result<(), RenderError> {
    check_out(path)?;
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp: PathBuf = path.with_file_name(format!(".{name}.{}.partial.png", std::process::id()));
    let result = draw(&tmp, scene, views).and_then(|()| publish(&tmp, path));
    let _ = std::fs::remove_file(&tmp);
    result
}

/// Whether `path` can take a new picture: named `*.png` and not there yet.
pub fn check_out(path: &Path) -> Result<(), RenderError> {
    if path.extension().is_none_or(|e| !e.eq_ignore_ascii_case("png")) {
        return Err(RenderError::NotPng(path.to_path_buf()));
    }
    if path.exists() {
        return Err(RenderError::Exists(path.to_path_buf()));
    }
    Ok(())
}

/// Move the finished `tmp` to `path` without replacing a file that appeared meanwhile.
fn publish(tmp: &Path, path: &Path) -> Result<(), RenderError> {
    let io = |error: std::io::Error| RenderError::Io { path: path.to_path_buf(), error };
    match std::fs::hard_link(tmp, path) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Err(RenderError::Exists(path.to_path_buf())),
        Err(_) if !path.exists() => std::fs::rename(tmp, path).map_err(io),
        Err(e) => Err(io(e)),
    }
}

fn rgb(c: [u8; 3]) -> plotters::style::RGBColor {
    plotters::style::RGBColor(c[0], c[1], c[2])
}

fn draw(path: &Path, scene: &Scene, views: &[View]) -> Result<(), RenderError> {
    use plotters::prelude::*;
    let fail = |e: &dyn std::fmt::Display| RenderError::Draw { path: path.to_path_buf(), message: e.to_string() };
    let (w, h) = image_size(views.len());
    let root = BitMapBackend::new(path, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let (header, body) = root.split_vertically(HEADER_H);

    // Title and legend.
    let seen = scene.seen_count();
    let title = format!(
        "{}: {:.2} % of {} vertices seen ({seen}) at {:.1} s",
        scene.name,
        scene.coverage_pct(),
        scene.vertices.len(),
        scene.time_s
    );
    let title_font = ("sans-serif", 24).into_font().color(&BLACK);
    header.draw(&Text::new(title, (16, 10), title_font)).map_err(|e| fail(&e))?;
    let legend_font = ("sans-serif", 17).into_font().color(&BLACK);
    let items: [(&str, [u8; 3], bool); 4] = [
        ("seen vertex (blue)", SEEN_RGB, false),
        ("unseen vertex (red)", UNSEEN_RGB, false),
        ("capsule path (amber)", CAPSULE_RGB, true),
        ("magnet path (green)", MAGNET_RGB, true),
    ];
    let mut x = 16i32;
    let y = 52i32;
    for (label, c, line) in items {
        if line {
            header.draw(&PathElement::new([(x, y), (x + 22, y)], rgb(c).stroke_width(3))).map_err(|e| fail(&e))?;
        } else {
            header.draw(&Circle::new((x + 11, y), 5, rgb(c).filled())).map_err(|e| fail(&e))?;
        }
        header.draw(&Text::new(label, (x + 28, y - 9), legend_font.clone())).map_err(|e| fail(&e))?;
        let (tw, _) = header.estimate_text_size(label, &legend_font).map_err(|e| fail(&e))?;
        x += 28 + tw as i32 + 26;
    }

    let panels = body.split_evenly((1, views.len()));
    for (panel, &view) in panels.iter().zip(views) {
        let (hi, vi, di, larger_nearer) = view.axes();
        let mm = |p: &[f64; 3], a: usize| p[a] * 1e3;
        // Data ranges (mm) over vertices and both paths, padded.
        let all = scene.vertices.iter().chain(&scene.capsule).chain(&scene.magnet);
        let (mut h0, mut h1, mut v0, mut v1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for p in all {
            h0 = h0.min(mm(p, hi));
            h1 = h1.max(mm(p, hi));
            v0 = v0.min(mm(p, vi));
            v1 = v1.max(mm(p, vi));
        }
        if !(h0.is_finite() && h1.is_finite() && v0.is_finite() && v1.is_finite()) {
            return Err(RenderError::NothingToDraw(path.to_path_buf()));
        }
        let pad = 0.04 * (h1 - h0).max(v1 - v0).max(1.0);
        let (h0, h1, v0, v1) = (h0 - pad, h1 + pad, v0 - pad, v1 + pad);
        let area = panel.titled(view.caption(), ("sans-serif", 19)).map_err(|e| fail(&e))?;
        let build = |hr: std::ops::Range<f64>, vr: std::ops::Range<f64>| {
            ChartBuilder::on(&area).margin(12).x_label_area_size(42).y_label_area_size(54).build_cartesian_2d(hr, vr)
        };
        // Equal aspect: the same mm per pixel on both axes of the plotting area.
        let (pw, ph) = build(0.0..1.0, 0.0..1.0).map_err(|e| fail(&e))?.plotting_area().dim_in_pixel();
        let scale = ((h1 - h0) / pw.max(1) as f64).max((v1 - v0) / ph.max(1) as f64);
        let (hc, vc) = ((h0 + h1) / 2.0, (v0 + v1) / 2.0);
        let (hw, vw) = (scale * pw as f64 / 2.0, scale * ph as f64 / 2.0);
        let mut chart = build(hc - hw..hc + hw, vc - vw..vc + vw).map_err(|e| fail(&e))?;
        let axis = |a: usize| ["x (mm)", "y (mm)", "z (mm)"][a];
        chart
            .configure_mesh()
            .x_desc(axis(hi))
            .y_desc(axis(vi))
            .light_line_style(WHITE.mix(0.0))
            .bold_line_style(BLACK.mix(0.08))
            .draw()
            .map_err(|e| fail(&e))?;
        // Vertices far to near (painter's order), so the wall nearest the viewer is on top.
        let mut order: Vec<usize> = (0..scene.vertices.len()).collect();
        let depth = |i: usize| if larger_nearer { scene.vertices[i][di] } else { -scene.vertices[i][di] };
        order.sort_by(|&a, &b| depth(a).total_cmp(&depth(b)));
        let (seen_c, unseen_c) = (rgb(SEEN_RGB), rgb(UNSEEN_RGB));
        chart
            .draw_series(order.iter().map(|&i| {
                let p = &scene.vertices[i];
                Circle::new((mm(p, hi), mm(p, vi)), 1, if scene.seen[i] { seen_c.filled() } else { unseen_c.filled() })
            }))
            .map_err(|e| fail(&e))?;
        // Each segment on its own: a thick polyline's miter joins spike far out of the stomach where the
        // path turns back on itself (a capsule bouncing off the wall), as the first pictures showed.
        for (points, c) in [(&scene.magnet, MAGNET_RGB), (&scene.capsule, CAPSULE_RGB)] {
            let style = rgb(c).stroke_width(2);
            let segments = points.windows(2).map(|w| [(mm(&w[0], hi), mm(&w[0], vi)), (mm(&w[1], hi), mm(&w[1], vi))]).filter(|[a, b]| a != b);
            chart.draw_series(segments.map(|ab| PathElement::new(ab.to_vec(), style))).map_err(|e| fail(&e))?;
        }
    }
    root.present().map_err(|e| fail(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn views_parse_two_or_three_different_ones() {
        assert_eq!(parse_views(DEFAULT_VIEWS).unwrap(), vec![View::Top, View::Side, View::Front]);
        assert_eq!(parse_views("front, top").unwrap(), vec![View::Front, View::Top]);
        for bad in ["top", "top,top", "top,back", ""] {
            assert!(parse_views(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn map_colours_are_sim_nodes() {
        let field = |name: &str, offset: u32| PointField { name: name.into(), offset, datatype: PointField::FLOAT32, count: 1 };
        let mut data = Vec::new();
        for (p, c) in [([1.0f32, 2.0, 3.0], MAP_SEEN), ([-1.0, 0.5, 0.0], MAP_UNSEEN)] {
            for x in p {
                data.extend_from_slice(&x.to_le_bytes());
            }
            data.extend_from_slice(&c.to_le_bytes());
        }
        let mut cloud = PointCloud2 {
            height: 1,
            width: 2,
            fields: vec![field("x", 0), field("y", 4), field("z", 8), field("rgb", 12)],
            point_step: 16,
            row_step: 32,
            data,
            ..Default::default()
        };
        let (v, s) = read_map(&cloud).unwrap();
        assert_eq!(v, vec![[1.0, 2.0, 3.0], [-1.0, 0.5, 0.0]]);
        assert_eq!(s, vec![true, false]);
        cloud.data[12] = 0x80; // neither blue nor red
        assert!(read_map(&cloud).unwrap_err().to_string().contains("point 0"));
        cloud.fields.pop();
        assert!(read_map(&cloud).unwrap_err().to_string().contains("rgb"));
    }

    /// The topics read are the table's.
    #[test]
    fn topics_are_the_tables() {
        let k = kinds();
        assert_eq!(k[0].1, "/coverage/map");
        assert_eq!(k[1].1, "/capsule/odom");
        assert_eq!(k[2].1, "/magnet/pose");
        assert_eq!(k[3].1, "/episode");
    }
}
