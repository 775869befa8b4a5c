//! Which floating-point path the network arithmetic takes on this CPU.
//!
//! gemm (under burn flex) picks its matrix kernels at run time: AVX-512 where the CPU has it and the
//! build has the `x86-v4` feature, AVX2 + FMA elsewhere. The kernels sum in different orders, so the
//! same seeds train to different weights on the two paths: training trajectories (and the shipped
//! policies' retraining results) depend on the CPU; the world, coverage, inference of a given
//! checkpoint (plain Rust) and lock-step equality do not. Every training run records this in its
//! `training.txt`.

/// The gemm kernel family this process uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GemmPath {
    /// AVX-512F kernels (CPU has them and the build has `x86-v4`).
    Avx512,
    /// AVX2 + FMA kernels.
    Avx2Fma,
    /// Anything else (older x86, other architectures).
    Other,
}

impl GemmPath {
    /// Short name, as written in `training.txt`.
    pub fn name(self) -> &'static str {
        match self {
            GemmPath::Avx512 => "avx512",
            GemmPath::Avx2Fma => "avx2+fma",
            GemmPath::Other => "other",
        }
    }
}

/// Whether this build may dispatch the AVX-512 kernels (feature `x86-v4`).
pub const BUILD_HAS_X86_V4: bool = cfg!(feature = "x86-v4");

/// The SIMD features of this CPU that decide the path (those it has, in a fixed order).
pub fn simd_flags() -> Vec<&'static str> {
    #[cfg(target_arch = "x86_64")]
    {
        let mut flags = Vec::new();
        macro_rules! probe {
            ($($f:tt),*) => { $( if std::arch::is_x86_feature_detected!($f) { flags.push($f); } )* };
        }
        probe!("sse4.2", "avx", "avx2", "fma", "avx512f", "avx512bw", "avx512dq", "avx512vl");
        flags
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        Vec::new()
    }
}

/// The kernel family gemm dispatches here (pulp's x86-v4 level needs avx512f/bw/dq/vl; x86-v3 avx2 + fma).
pub fn gemm_path() -> GemmPath {
    let flags = simd_flags();
    let has = |f: &str| flags.contains(&f);
    if BUILD_HAS_X86_V4 && ["avx512f", "avx512bw", "avx512dq", "avx512vl"].iter().all(|f| has(f)) {
        GemmPath::Avx512
    } else if has("avx2") && has("fma") {
        GemmPath::Avx2Fma
    } else {
        GemmPath::Other
    }
}

/// The CPU's model name (`/proc/cpuinfo`), or "unknown".
pub fn model_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| t.lines().find(|l| l.starts_with("model name")).and_then(|l| l.split_once(':')).map(|(_, v)| v.trim().to_string()))
        .unwrap_or_else(|| "unknown".into())
}

/// One line for `training.txt`: CPU model, SIMD flags, build feature and the gemm path in use.
pub fn describe() -> String {
    format!(
        "cpu: {}; simd: {}; build x86-v4: {}; gemm path: {}",
        model_name(),
        simd_flags().join(" "),
        if BUILD_HAS_X86_V4 { "on" } else { "off" },
        gemm_path().name()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_path_follows_the_build_feature_and_the_cpu() {
        let flags = simd_flags();
        let avx512 = ["avx512f", "avx512bw", "avx512dq", "avx512vl"].iter().all(|f| flags.contains(f));
        assert_eq!(gemm_path() == GemmPath::Avx512, BUILD_HAS_X86_V4 && avx512);
        let line = describe();
        assert!(line.contains("gemm path: ") && !line.contains('\n'), "{line}");
    }
}

/// One core's peak f32 arithmetic, FLOP/s, for the kernel path in use: FMA units × SIMD lanes × 2
/// (an FMA is two FLOPs) × the clock. Two 256-bit FMA pipes on AVX2 + FMA cores (AMD Zen, Intel since
/// Haswell): 32 FLOP per cycle; AVX-512 cores: 64 (two 512-bit pipes; some parts have one). The clock is
/// /proc/cpuinfo's current `cpu MHz` of the first core (`None` where that is unknown).
pub fn peak_flops_per_core() -> Option<f64> {
    let per_cycle = match gemm_path() {
        GemmPath::Avx512 => 64.0,
        GemmPath::Avx2Fma => 32.0,
        GemmPath::Other => return None,
    };
    let text = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    let mhz: f64 = text.lines().find(|l| l.starts_with("cpu MHz"))?.split(':').nth(1)?.trim().parse().ok()?;
    Some(per_cycle * mhz * 1e6)
}
