//! Simulated time ↔ `builtin_interfaces/Time` (sec, nanosec), computed from the control-step index
//! so every node gets the same stamp for the same step.

/// Control step of the world, s (its home is `sim_core::world::CONTROL_DT`).
pub use sim_core::world::CONTROL_DT as CONTROL_DT_S;

/// Nanoseconds per control step (exact, so stamps never drift; `sim_core::world::CONTROL_DT_NS`).
pub use sim_core::world::CONTROL_DT_NS;

/// `(sec, nanosec)` of control step `k`.
pub fn step_stamp(k: u64) -> (i32, u32) {
    let ns = k as i64 * CONTROL_DT_NS;
    ((ns / 1_000_000_000) as i32, (ns % 1_000_000_000) as u32)
}

/// The control-step index of a stamp (nearest).
pub fn stamp_to_step(sec: i32, nanosec: u32) -> u64 {
    let ns = sec as i64 * 1_000_000_000 + nanosec as i64;
    ((ns + CONTROL_DT_NS / 2) / CONTROL_DT_NS).max(0) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_round_trip() {
        for k in [0u64, 1, 9, 10, 11, 1499, 1500] {
            let (s, n) = step_stamp(k);
            assert_eq!(stamp_to_step(s, n), k);
        }
        assert_eq!(step_stamp(15), (1, 500_000_000));
    }
}
