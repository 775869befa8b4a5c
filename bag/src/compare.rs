//! The paper's Table II from bags: coverage (%) at given times since each episode's start, from the
//! `/coverage` topic (magscan_msgs/Coverage), linearly interpolated between the recorded control
//! steps; per bag the mean and standard deviation over the episodes it holds; and a coverage-vs-time
//! PNG.
//!
//! Time base: the Coverage header stamp (simulation time at the end of the control step) minus
//! the episode's start, from `/episode` (magscan_msgs/Episode) when recorded. Without `/episode`
//! the start is the first Coverage stamp of the episode (sim_node publishes the episode's first
//! state, step 0, at the start). An episode ends at its Episode `end`, where the next episode starts,
//! or where the coverage ratio drops (a reset). At a time after the episode ended the coverage is the
//! final value (seen vertices stay seen); at a time the recording does not reach it is `None`.
//! Copies of one state (same stamp: the sim republishes while it waits) count once.

use std::collections::BTreeMap;
use std::path::Path;

use magscan_msgs::{Coverage, Episode, RosMessage};

use crate::{BagError, BagReader};

/// Coverage topic (`magscan_msgs::topics::COVERAGE` in the root namespace).
pub const COVERAGE_TOPIC: &str = "/coverage";
/// Episode topic (`magscan_msgs::topics::EPISODE` in the root namespace).
pub const EPISODE_TOPIC: &str = "/episode";

/// The coverage curve of one bag's first episode.
#[derive(Debug, Clone, PartialEq)]
pub struct CoverageCurve {
    /// Bag name (its directory name).
    pub name: String,
    /// (time since episode start (s), coverage (%)), in time order.
    pub points: Vec<(f64, f64)>,
    /// Whether the episode is known to have ended within the recording.
    pub ended: bool,
}

/// Why a curve could not be extracted.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// Reading the bag failed.
    #[error(transparent)]
    Bag(#[from] BagError),
    /// The bag has no coverage.
    #[error("{0}: no {COVERAGE_TOPIC} messages (magscan_msgs/msg/Coverage) in the bag")]
    NoCoverage(String),
    /// A message did not decode.
    #[error("{bag}: {topic} message {index}: {message}")]
    Decode {
        /// Bag.
        bag: String,
        /// Topic.
        topic: &'static str,
        /// Message number on the topic.
        index: usize,
        /// Decoder error.
        message: String,
    },
    /// Drawing the plot failed.
    #[error("{}: {message}", path.display())]
    Plot {
        /// The PNG.
        path: std::path::PathBuf,
        /// The drawing error.
        message: String,
    },
    /// A `--times` entry that is not a number.
    #[error("--times: {0:?} is not a number of seconds")]
    TimeNotNumber(String),
    /// A `--times` entry that is negative or not finite.
    #[error("--times: {0:?} must be a finite time >= 0 s")]
    TimeOutOfRange(String),
}

/// The coverage of every episode a bag holds, in episode order.
#[derive(Debug, Clone, PartialEq)]
pub struct BagCoverage {
    /// Bag name (its directory name).
    pub name: String,
    /// One curve per episode (at least one).
    pub episodes: Vec<CoverageCurve>,
}

impl BagCoverage {
    /// The values of the episodes that reach `t`.
    fn values_at(&self, t: f64) -> Vec<f64> {
        self.episodes.iter().filter_map(|c| c.at(t)).collect()
    }

    /// Mean coverage (%) at `t` over the episodes that reach it (`None` if none does).
    pub fn mean_at(&self, t: f64) -> Option<f64> {
        let v = self.values_at(t);
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    }

    /// Sample standard deviation (n − 1) of the coverage (%) at `t` over the episodes that reach it
    /// (`None` for fewer than two).
    pub fn std_at(&self, t: f64) -> Option<f64> {
        let v = self.values_at(t);
        if v.len() < 2 {
            return None;
        }
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        Some((v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt())
    }

    /// Mean final coverage (%) over the episodes.
    pub fn mean_final(&self) -> Option<f64> {
        let v: Vec<f64> = self.episodes.iter().filter_map(|c| c.points.last().map(|p| p.1)).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    }
}

/// Extract the first episode's coverage curve from a bag.
pub fn coverage_curve(path: &Path) -> Result<CoverageCurve, CompareError> {
    let mut bag = bag_coverage(path)?;
    Ok(bag.episodes.swap_remove(0))
}

/// Extract every episode's coverage curve from a bag.
pub fn bag_coverage(path: &Path) -> Result<BagCoverage, CompareError> {
    let reader = BagReader::open(path)?;
    let name = reader.name();
    let mut coverages = Vec::new();
    let mut episodes = Vec::new();
    let mut decode_error = None;
    // A bag recorded in a namespace has `/ns/coverage` and `/ns/episode`: the first coverage topic
    // seen picks the namespace.
    let mut namespace: Option<String> = None;
    reader.for_each_message(None, |m| {
        if decode_error.is_some() {
            return;
        }
        let (ns, name) = match m.topic.rfind('/') {
            Some(i) => (&m.topic[..i], &m.topic[i..]),
            None => return,
        };
        if name != COVERAGE_TOPIC && name != EPISODE_TOPIC {
            return;
        }
        if name == COVERAGE_TOPIC && namespace.is_none() {
            namespace = Some(ns.to_string());
        }
        if namespace.as_deref().is_some_and(|n| n != ns) {
            return;
        }
        if name == COVERAGE_TOPIC {
            match Coverage::from_cdr(&m.data) {
                Ok(c) => coverages.push(c),
                Err(e) => decode_error = Some((COVERAGE_TOPIC, coverages.len(), e.to_string())),
            }
        } else {
            match Episode::from_cdr(&m.data) {
                Ok(e) => episodes.push(e),
                Err(e) => decode_error = Some((EPISODE_TOPIC, episodes.len(), e.to_string())),
            }
        }
    })?;
    if let Some((topic, index, message)) = decode_error {
        return Err(CompareError::Decode { bag: name, topic, index, message });
    }
    if coverages.is_empty() {
        return Err(CompareError::NoCoverage(name));
    }
    let episodes = curves_from_messages(&name, &coverages, &episodes);
    Ok(BagCoverage { name, episodes })
}

/// One episode's curve: the coverages from index `from` on, stamped at or after `start_ns` (and at or
/// before `end_ns`, before `next_start_ns`), until the ratio drops. Returns the curve and the index
/// where the next episode's coverages may begin.
fn one_curve(name: &str, coverages: &[Coverage], from: usize, start_ns: i64, mut end_ns: Option<i64>, next_start_ns: Option<i64>) -> (CoverageCurve, usize) {
    let mut points: Vec<(f64, f64)> = Vec::new();
    let mut last_ratio = f64::NEG_INFINITY;
    let mut last_stamp = i64::MIN;
    let mut i = from;
    while i < coverages.len() {
        let c = &coverages[i];
        let stamp = c.header.stamp.to_nanos();
        if next_start_ns.is_some_and(|next| stamp >= next) || end_ns.is_some_and(|end| stamp > end) {
            break;
        }
        i += 1;
        if stamp < start_ns || stamp <= last_stamp {
            continue; // before the episode, or a duplicate
        }
        if c.ratio < last_ratio {
            end_ns = Some(last_stamp); // reset: the next episode began
            i -= 1;
            break;
        }
        points.push(((stamp - start_ns) as f64 * 1e-9, 100.0 * c.ratio));
        last_ratio = c.ratio;
        last_stamp = stamp;
    }
    let ended = end_ns.is_some() || next_start_ns.is_some();
    (CoverageCurve { name: name.to_string(), points, ended }, i)
}

/// Every episode's curve from decoded messages (see the module docs for the rules): the episodes of
/// `/episode` in index order when recorded, else the runs between coverage resets. Episodes with no
/// coverage are left out; there is always at least one curve for non-empty `coverages`.
pub fn curves_from_messages(name: &str, coverages: &[Coverage], episodes: &[Episode]) -> Vec<CoverageCurve> {
    // (index, start, end) per episode; the latest message about an episode carries its end.
    let mut spans: BTreeMap<u32, (i64, Option<i64>)> = BTreeMap::new();
    for e in episodes {
        let end = Some(e.end.to_nanos()).filter(|&t| t > 0);
        let span = spans.entry(e.index).or_insert((e.start.to_nanos(), None));
        span.1 = span.1.max(end);
    }
    let mut curves = Vec::new();
    if spans.is_empty() {
        let mut from = 0;
        while from < coverages.len() {
            let start_ns = coverages[from].header.stamp.to_nanos();
            let (curve, next) = one_curve(name, coverages, from, start_ns, None, None);
            curves.push(curve);
            from = next.max(from + 1);
        }
    } else {
        let spans: Vec<(i64, Option<i64>)> = spans.into_values().collect();
        for (k, &(start_ns, end_ns)) in spans.iter().enumerate() {
            let next_start_ns = spans.get(k + 1).map(|s| s.0);
            let (curve, _) = one_curve(name, coverages, 0, start_ns, end_ns, next_start_ns);
            if !curve.points.is_empty() {
                curves.push(curve);
            }
        }
    }
    if curves.is_empty() {
        // /episode recorded, but no coverage inside any of its episodes: fall back to the stamps.
        let start_ns = coverages[0].header.stamp.to_nanos();
        curves.push(one_curve(name, coverages, 0, start_ns, None, None).0);
    }
    curves
}

impl CoverageCurve {
    /// Coverage (%) at `t` s since the episode start, linearly interpolated; the final value
    /// after the episode ended; `None` outside the recorded span otherwise.
    pub fn at(&self, t: f64) -> Option<f64> {
        let (first, last) = (self.points.first()?, self.points.last()?);
        if t < first.0 {
            return None;
        }
        if t >= last.0 {
            return (t == last.0 || self.ended).then_some(last.1);
        }
        let i = self.points.partition_point(|p| p.0 <= t); // points[i-1].0 <= t < points[i].0
        let (a, b) = (self.points[i - 1], self.points[i]);
        Some(a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0))
    }

    /// Time of the last recorded step (s since the start).
    pub fn duration(&self) -> f64 {
        self.points.last().map_or(0.0, |p| p.0)
    }
}

/// JSON key of a time: "60" for 60 s, "60.02" otherwise.
pub fn time_key(t: f64) -> String {
    if t.fract() == 0.0 {
        format!("{}", t as i64)
    } else {
        format!("{t}")
    }
}

/// `{"times":[…],"bags":[{"name":…,"episodes":N,"coverage_at":{"60":mean,…},"std_at":{"60":sd|null,…},
/// "final_coverage":mean,"duration_s":…,"episode_coverage_at":[{"60":…},…]}]}`: `coverage_at` is the mean
/// over the bag's episodes, `std_at` their sample standard deviation (null for one episode), and
/// `duration_s` the longest episode's recorded span.
pub fn report_json(times: &[f64], bags: &[BagCoverage]) -> serde_json::Value {
    let at_map = |f: &dyn Fn(f64) -> Option<f64>| -> serde_json::Map<String, serde_json::Value> {
        times.iter().map(|&t| (time_key(t), serde_json::json!(f(t)))).collect()
    };
    let rows: Vec<serde_json::Value> = bags
        .iter()
        .map(|b| {
            let per_episode: Vec<serde_json::Value> = b.episodes.iter().map(|c| serde_json::Value::Object(at_map(&|t| c.at(t)))).collect();
            serde_json::json!({
                "name": b.name,
                "episodes": b.episodes.len(),
                "coverage_at": at_map(&|t| b.mean_at(t)),
                "std_at": at_map(&|t| b.std_at(t)),
                "final_coverage": b.mean_final(),
                "duration_s": b.episodes.iter().map(CoverageCurve::duration).fold(0.0, f64::max),
                "episode_coverage_at": per_episode,
            })
        })
        .collect();
    serde_json::json!({ "times": times, "bags": rows })
}

/// A plain-text table: one row per bag (its episode count, then the mean coverage at each time,
/// `± sd` when the bag holds more than one episode).
pub fn report_table(times: &[f64], bags: &[BagCoverage]) -> String {
    let width = bags.iter().map(|c| c.name.len()).max().unwrap_or(3).max(3);
    let cell = |b: &BagCoverage, t: f64| match (b.mean_at(t), b.std_at(t)) {
        (None, _) => "-".to_string(),
        (Some(m), None) => format!("{m:.2} %"),
        (Some(m), Some(sd)) => format!("{m:.2} ± {sd:.2} %"),
    };
    let col = bags.iter().flat_map(|b| times.iter().map(|&t| cell(b, t).chars().count())).max().unwrap_or(0).max(9);
    let mut out = format!("{:<width$}  {:>8}", "bag", "episodes");
    for &t in times {
        out += &format!("  {:>col$}", format!("{} s", time_key(t)));
    }
    out.push('\n');
    for b in bags {
        out += &format!("{:<width$}  {:>8}", b.name, b.episodes.len());
        for &t in times {
            out += &format!("  {:>col$}", cell(b, t));
        }
        out.push('\n');
    }
    out
}

/// Draw each bag's mean curve (every control step, over the episodes that reach it) into a PNG
/// (coverage % against time s), with the compare times marked.
pub fn plot_png(path: &Path, times: &[f64], bags: &[BagCoverage]) -> Result<(), CompareError> {
    use plotters::prelude::*;
    let fail = |e: &dyn std::fmt::Display| CompareError::Plot { path: path.to_path_buf(), message: e.to_string() };
    let duration = |b: &BagCoverage| b.episodes.iter().map(CoverageCurve::duration).fold(0.0, f64::max);
    let t_max = bags.iter().map(duration).chain(times.iter().copied()).fold(1.0, f64::max);
    let root = BitMapBackend::new(path, (960, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Stomach coverage", ("sans-serif", 26))
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..t_max * 1.02, 0.0..100.0)
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .x_desc("time since episode start (s)")
        .y_desc("coverage (%)")
        .draw()
        .map_err(|e| fail(&e))?;
    for &t in times {
        chart.draw_series(LineSeries::new([(t, 0.0), (t, 100.0)], BLACK.mix(0.25))).map_err(|e| fail(&e))?;
    }
    for (i, b) in bags.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        // One episode: its own points; several: the mean at every control step.
        let points: Vec<(f64, f64)> = if b.episodes.len() == 1 {
            b.episodes[0].points.clone()
        } else {
            let steps = (duration(b) * 10.0).round() as usize;
            (0..=steps).filter_map(|k| {
                let t = k as f64 / 10.0;
                b.mean_at(t).map(|m| (t, m))
            }).collect()
        };
        let label = if b.episodes.len() == 1 { b.name.clone() } else { format!("{} (mean of {})", b.name, b.episodes.len()) };
        chart
            .draw_series(LineSeries::new(points, color.stroke_width(2)))
            .map_err(|e| fail(&e))?
            .label(label)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))?;
    Ok(())
}

/// Parse `--times 60,120,150`.
pub fn parse_times(text: &str) -> Result<Vec<f64>, CompareError> {
    text.split(',')
        .map(|s| {
            let t: f64 = s.trim().parse().map_err(|_| CompareError::TimeNotNumber(s.to_string()))?;
            if !t.is_finite() || t < 0.0 {
                return Err(CompareError::TimeOutOfRange(s.to_string()));
            }
            Ok(t)
        })
        .collect()
}

/// Unique names for the bags (directory names; duplicates get " (2)", " (3)", ...).
pub fn dedup_names(bags: &mut [BagCoverage]) {
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    for c in bags.iter_mut() {
        let n = seen.entry(c.name.clone()).or_insert(0);
        *n += 1;
        if *n > 1 {
            c.name = format!("{} ({n})", c.name);
        }
    }
}

#[cfg(test)]
mod tests {
    use magscan_msgs::topics;

    /// The topics read are the table's, in the root namespace (where `bags/record.sh` records).
    #[test]
    fn topics_are_the_tables_in_the_root_namespace() {
        assert_eq!(super::COVERAGE_TOPIC, format!("/{}", topics::COVERAGE.name()));
        assert_eq!(super::EPISODE_TOPIC, format!("/{}", topics::EPISODE.name()));
    }
}
