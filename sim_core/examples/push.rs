use sim_core::world::{World, WorldConfig};
use sim_core::Vec3;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let force: f64 = args.get(1).map(|s| s.parse().unwrap()).unwrap_or(1.0);
    let mut cfg = WorldConfig::default();
    cfg.physics.substeps = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(20);
    let mut w = World::new(&cfg).unwrap();
    let mut escapes = 0;
    let mut k = 0u64;
    for seed in 0..20u64 {
        w.reset(seed);
        let m = w.magnet_position();
        for i in 0..50 {
            k += 1;
            let a = (k as f64 * 2.399963) % std::f64::consts::TAU;
            let b = ((k * 7919 % 1000) as f64 / 1000.0) * 2.0 - 1.0;
            let dir = Vec3::new(a.cos() * (1.0 - b * b).sqrt(), a.sin() * (1.0 - b * b).sqrt(), b);
            w.step_with_push(m, dir * force);
            let p = w.capsule_state().position;
            if !w.contains(&p) { escapes += 1; println!("escape seed {seed} step {i} at {:?}", p.as_slice()); break; }
        }
    }
    println!("force {force}: escapes {escapes}/20 recoveries {}", w.wall_recoveries());
}
