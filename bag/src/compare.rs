//! The paper's Table II from bags: coverage (%) at given times since the episode start, from the
//! `/coverage` topic (magscan_msgs/Coverage), linearly interpolated between the recorded control
//! steps, and a coverage-vs-time PNG.
//!
//! Time base: the Coverage header stamp (simulation time at the end of the control step) minus
//! the episode's start, from `/episode` (magscan_msgs/Episode) when recorded. Without `/episode`
//! the start is the first Coverage stamp (sim_node publishes the episode's first state, step 0, at
//! the start). Only the bag's first episode is used; an episode ends at its Episode `end`, or where
//! the coverage ratio drops (a reset). At a time after the episode ended the coverage is the final
//! value (seen vertices stay seen); at a time the recording does not reach it is `None`.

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

/// Extract the first episode's coverage curve from a bag.
pub fn coverage_curve(path: &Path) -> Result<CoverageCurve, CompareError> {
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
    Ok(curve_from_messages(name, &coverages, &episodes))
}

/// The first episode's curve from decoded messages (see the module docs for the rules).
pub fn curve_from_messages(name: String, coverages: &[Coverage], episodes: &[Episode]) -> CoverageCurve {
    let first_episode = episodes.iter().min_by_key(|e| e.index);
    let (start_ns, mut end_ns) = match first_episode {
        Some(e) => {
            // The latest message about that episode carries its end, if it ended.
            let end = episodes.iter().filter(|x| x.index == e.index).map(|x| x.end.to_nanos()).max().filter(|&t| t > 0);
            (e.start.to_nanos(), end)
        }
        None => (coverages[0].header.stamp.to_nanos(), None),
    };
    let mut points: Vec<(f64, f64)> = Vec::new();
    let mut last_ratio = f64::NEG_INFINITY;
    let mut last_stamp = i64::MIN;
    for c in coverages {
        let stamp = c.header.stamp.to_nanos();
        if stamp < start_ns || stamp <= last_stamp {
            continue; // before the episode, or a duplicate
        }
        if end_ns.is_some_and(|end| stamp > end) {
            break;
        }
        if c.ratio < last_ratio {
            end_ns = Some(last_stamp); // reset: the next episode began
            break;
        }
        points.push(((stamp - start_ns) as f64 * 1e-9, 100.0 * c.ratio));
        last_ratio = c.ratio;
        last_stamp = stamp;
    }
    CoverageCurve { name, points, ended: end_ns.is_some() }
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

/// `{"times":[…],"bags":[{"name":…,"coverage_at":{"60":…}, "final_coverage":…, "duration_s":…}]}`
pub fn report_json(times: &[f64], curves: &[CoverageCurve]) -> serde_json::Value {
    let bags: Vec<serde_json::Value> = curves
        .iter()
        .map(|c| {
            let at: serde_json::Map<String, serde_json::Value> = times.iter().map(|&t| (time_key(t), serde_json::json!(c.at(t)))).collect();
            serde_json::json!({
                "name": c.name,
                "coverage_at": at,
                "final_coverage": c.points.last().map(|p| p.1),
                "duration_s": c.duration(),
            })
        })
        .collect();
    serde_json::json!({ "times": times, "bags": bags })
}

/// A plain-text table: one row per bag, one column per time.
pub fn report_table(times: &[f64], curves: &[CoverageCurve]) -> String {
    let width = curves.iter().map(|c| c.name.len()).max().unwrap_or(3).max(3);
    let mut out = format!("{:<width$}", "bag");
    for &t in times {
        out += &format!("  {:>9}", format!("{} s", time_key(t)));
    }
    out.push('\n');
    for c in curves {
        out += &format!("{:<width$}", c.name);
        for &t in times {
            out += &format!("  {:>9}", c.at(t).map_or("-".to_string(), |v| format!("{v:.2} %")));
        }
        out.push('\n');
    }
    out
}

/// Draw every curve into a PNG (coverage % against time s), with the compare times marked.
pub fn plot_png(path: &Path, times: &[f64], curves: &[CoverageCurve]) -> Result<(), CompareError> {
    use plotters::prelude::*;
    let fail = |e: &dyn std::fmt::Display| CompareError::Plot { path: path.to_path_buf(), message: e.to_string() };
    let t_max = curves.iter().map(|c| c.duration()).chain(times.iter().copied()).fold(1.0, f64::max);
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
    for (i, c) in curves.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(c.points.iter().copied(), color.stroke_width(2)))
            .map_err(|e| fail(&e))?
            .label(c.name.clone())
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
pub fn dedup_names(curves: &mut [CoverageCurve]) {
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    for c in curves.iter_mut() {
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
