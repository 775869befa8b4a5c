//! `/coverage/regions` (sensor_msgs/PointCloud2): the seen fraction of each coarse region of the
//! stomach wall after every control step — the per-region map of the environment's `extended`
//! observation (`sim_core::env::coarse_map`), so a policy node can build that observation exactly.
//!
//! One point per region, in region order (point i = region i): `x`, `y`, `z` (float32, m: the
//! centre of the region's cell in the world frame) and `seen_fraction` (float32: seen vertices /
//! vertices of the region, 1 for a region without vertices, as the environment counts it). The
//! values are the environment's f32s, so they cross DDS exactly.

use magscan_msgs::sensor_msgs::{PointCloud2, PointField};

/// Bytes per point: x, y, z, seen_fraction.
const POINT_STEP: u32 = 16;
/// Byte offset of `seen_fraction` in a point.
const FRACTION_OFFSET: usize = 12;

/// The cloud for control step `k` in `frame`: `centres[i]` (m) and `fractions[i]` of region i.
pub fn regions_cloud(k: u64, frame: &str, centres: &[[f64; 3]], fractions: &[f32]) -> PointCloud2 {
    let field = |name: &str, offset: u32| PointField { name: name.to_string(), offset, datatype: PointField::FLOAT32, count: 1 };
    let n = fractions.len().min(centres.len());
    let mut data = Vec::with_capacity(n * POINT_STEP as usize);
    for (c, f) in centres.iter().zip(fractions) {
        for v in [c[0] as f32, c[1] as f32, c[2] as f32, *f] {
            data.extend_from_slice(&v.to_le_bytes());
        }
    }
    PointCloud2 {
        header: crate::convert::header(k, frame),
        height: 1,
        width: n as u32,
        fields: vec![field("x", 0), field("y", 4), field("z", 8), field("seen_fraction", FRACTION_OFFSET as u32)],
        is_bigendian: false,
        point_step: POINT_STEP,
        row_step: POINT_STEP * n as u32,
        data,
        is_dense: true,
    }
}

/// A `/coverage/regions` cloud of another layout than [`regions_cloud`]'s.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("/coverage/regions: expected {expected} little-endian points of x, y, z, seen_fraction (float32), got {points} points of {point_step} bytes")]
pub struct RegionsError {
    /// Regions expected.
    pub expected: usize,
    /// Points in the cloud.
    pub points: usize,
    /// Bytes per point in the cloud.
    pub point_step: u32,
}

/// The per-region seen fractions of a `/coverage/regions` cloud with exactly `regions` points;
/// a cloud of another layout is a one-line error.
pub fn fractions_from_cloud(c: &PointCloud2, regions: usize) -> Result<Vec<f32>, RegionsError> {
    let has_field = c.fields.iter().any(|f| f.name == "seen_fraction" && f.offset as usize == FRACTION_OFFSET && f.datatype == PointField::FLOAT32);
    let n = (c.width as usize) * (c.height as usize);
    if !has_field || c.is_bigendian || c.point_step != POINT_STEP || n != regions || c.data.len() != n * POINT_STEP as usize {
        return Err(RegionsError { expected: regions, points: n, point_step: c.point_step });
    }
    Ok(c.data
        .chunks_exact(POINT_STEP as usize)
        .map(|p| f32::from_le_bytes([p[FRACTION_OFFSET], p[FRACTION_OFFSET + 1], p[FRACTION_OFFSET + 2], p[FRACTION_OFFSET + 3]]))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use magscan_msgs::RosMessage;

    #[test]
    fn fractions_cross_cdr_exactly_and_bad_layouts_are_errors() {
        let mut fractions: Vec<f32> = (0..32).map(|i| (i as f32 / 31.0).powf(1.7)).collect();
        fractions[5] = f32::MIN_POSITIVE / 3.0; // subnormal
        let centres: Vec<[f64; 3]> = (0..32).map(|i| [i as f64 * 0.01, -0.02, 0.003]).collect();
        let cloud = regions_cloud(12, "world", &centres, &fractions);
        let back = PointCloud2::from_cdr(&cloud.to_cdr()).unwrap();
        let got = fractions_from_cloud(&back, 32).unwrap();
        assert_eq!(got.iter().map(|f| f.to_bits()).collect::<Vec<_>>(), fractions.iter().map(|f| f.to_bits()).collect::<Vec<_>>());
        assert_eq!(crate::convert::time_step(&back.header.stamp), 12);
        let e = fractions_from_cloud(&back, 16).unwrap_err().to_string();
        assert!(e.contains("expected 16") && !e.contains('\n'), "{e}");
        let mut short = back.clone();
        short.data.truncate(100);
        assert!(fractions_from_cloud(&short, 32).is_err());
        let mut other = back;
        other.fields[3].name = "rgb".into();
        assert!(fractions_from_cloud(&other, 32).is_err());
    }
}
